//! The task configuration: one struct with named fields and documented defaults ([`EnvConfig`]), how
//! keyword arguments build it (`from_keywords`, with the precedence rules) and its validation. Split by
//! concern: the fault schedule and autoreset modes (`mode`), keyword values and their conversions
//! (`values`), the declaration of every keyword (`keywords`) and the presets (`presets`).

mod keywords;
mod mode;
mod presets;
mod values;

use crate::analysis::{fault_hover_cone_rate, hover_rotor_rates};
use crate::params::{check_range, num, Error, Params};

use super::delay::Latency;
use super::disturbances::Disturbances;
use super::faults::{FailedRotors, Faults};
use super::layout::{ObservationLayout, MAX_ACTION_HISTORY};
use super::randomize::Randomization;
use super::sensors::Sensors;
use super::task::{Land, RewardWeights, Task, Track};

pub use keywords::{keyword, physics_from_keywords, Keyword, KEYWORDS};
pub use mode::{Autoreset, Mode};
use values::text;
pub use values::Value;

/// Episode length of the registered envs, in control steps (10 s at 100 Hz); the core itself truncates at
/// `max_steps`, which the Python envs set from it.
pub const EPISODE_STEPS: u32 = 1000;

/// Most physics steps per control step.
pub const MAX_SUBSTEPS: usize = 10_000;

/// States whose magnitude exceeds this are treated as diverged, like non-finite ones (and the settings
/// that would reach it are refused).
pub const DIVERGENCE_BOUND: f64 = 1e6;

/// Actuator realism: a per-episode motor time constant (the loop latency is [`Latency`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuators {
    /// Range [s] from which each episode draws the cone-motor and the rotor-motor time constants
    /// (independently, uniform); `None` keeps the nominal `cone_motor_tau`/`rotor_motor_tau`
    /// (default: `None`; v1: 10-50 ms).
    pub motor_tau_range: Option<(f64, f64)>,
}

/// Configuration shared by every environment of a batch. `Default` is `QuadCone-v0`'s; [`EnvConfig::v1`]
/// is the realistic preset. Build one with struct-update syntax or [`EnvConfig::set`], then
/// [`EnvConfig::validated`] (which [`super::EnvCore::new`] calls).
#[derive(Debug, Clone, PartialEq)]
pub struct EnvConfig {
    /// When the faults strike (default: healthy).
    pub mode: Mode,
    /// Nominal physics parameters (Fig. 9; their `cone_rate_max`/`rotor_rate_max` are set from the two
    /// fields below by `validated`).
    pub params: Params,
    /// Cone-motor rate limit θ̇_max [rad/s], which scales the actions (default: 2·θ̇_c of eq. 32-33).
    pub cone_rate_max: Option<f64>,
    /// Rotor-motor rate limit ϖ_max [rad/s], which scales the actions (default: 2·ϖ_2 of eq. 29).
    pub rotor_rate_max: Option<f64>,
    /// Physics steps per control step (default: 10, i.e. 1 ms physics and 100 Hz control).
    pub substeps: usize,
    /// Target position, world frame [m] (default: (0, 0, 1)).
    pub target: [f64; 3],
    /// Window [s] inside which the fault instant of `FaultInjection` is drawn (default: 1-5 s).
    pub fault_window: (f64, f64),
    /// `FaultInjection`: probability that an episode's faults are present from the first step instead
    /// (default: 0; v1: 0.5).
    pub fault_at_start_probability: f64,
    /// Episode length in control steps; 0 = no limit in the core (the caller truncates).
    pub max_steps: u32,
    /// Distance from the target beyond which the episode terminates [m] (default: 2).
    pub terminate_distance: f64,
    /// After a rotor failure, whether its cone motor may spin backwards (eq. 37) or only forwards
    /// (Fig. 15, the default).
    pub allow_reverse_cone: bool,
    /// Observation layout (default: v0's 35 entries; v1: 38, with measured motor rates and a fault
    /// flag per arm).
    pub observation: ObservationLayout,
    /// Past actions appended to the observation, newest first (default: 0, at most
    /// [`MAX_ACTION_HISTORY`]): what a controller knows of the commands still on their way to the motors.
    pub action_history: usize,
    /// The loop block in the observation (default: off): the episode's delays and motor time constants, as a
    /// setup that measured its latency and its motors knows them.
    pub observe_loop: bool,
    pub faults: Faults,
    pub actuators: Actuators,
    /// The actuation and observation delays (default: none, in v0 and v1).
    pub latency: Latency,
    pub sensors: Sensors,
    pub randomization: Randomization,
    pub disturbances: Disturbances,
    /// What the vehicle is asked to do (default: hover at `target`), the tracking task's reference family
    /// and the reward's weights (default: the hover reward's).
    pub task: Task,
    pub track: Track,
    pub land: Land,
    pub reward: RewardWeights,
}

/// The physics fields that domain randomisation draws per episode, each with its half-width keyword.
pub const RANDOMIZED: [(&str, &str); 5] = [
    ("mass", "randomize_mass"),
    ("body_inertia", "randomize_inertia"),
    ("k_f", "randomize_k_f"),
    ("k_m", "randomize_k_m"),
    ("arm_length", "randomize_arm_length"),
];

/// The tracking task's keywords (refused with another task).
pub const TRACK_KEYWORDS: [&str; 7] = [
    "reference",
    "reference_speed_max",
    "reference_accel_max",
    "reference_half_width",
    "reference_period",
    "reference_extent",
    "reference_preview",
];

/// The landing task's keywords (refused with another task).
pub const LAND_KEYWORDS: [&str; 5] = [
    "start_height",
    "landing_gear",
    "descent_speed",
    "ground_effect_radius",
    "touchdown_miss_bonus",
];

/// How keywords that act on the same quantity combine (docs/SCENARIO.md lists these): a keyword the
/// caller passes is applied, or the call is refused naming both keywords.
pub const PRECEDENCE: &[(&str, &str, &str)] = &[
    (
        "motor_tau, cone_motor_tau, rotor_motor_tau",
        "motor_tau_range",
        "a time constant given alone switches the preset's draw off; given with a range: refused; \
         motor_tau_range=None switches the draw off",
    ),
    (
        "mass, body_inertia, k_f, k_m, arm_length",
        "randomize_mass, randomize_inertia, randomize_k_f, randomize_k_m, randomize_arm_length",
        "a nominal value given alone switches the preset's draw of that quantity off; given with its \
         half-width: drawn around the given value",
    ),
    (
        "action_delay, observation_delay",
        "action_delay_range, observation_delay_range",
        "a range draws its delay per episode; given with a non-zero fixed delay of the same kind: refused",
    ),
    (
        "reference, reference_speed_max, reference_accel_max, reference_half_width, reference_period, \
         reference_extent, reference_preview",
        "task",
        "the reference keywords apply only with task='track'; given with task='hover': refused",
    ),
    (
        "start_height, landing_gear, descent_speed, ground_effect_radius, touchdown_miss_bonus",
        "task",
        "the landing keywords apply only with task='land'; given with another task: refused",
    ),
    (
        "failed_rotors",
        "fault_pattern_weights",
        "the weights apply only to failed_rotors='random'; weights with any other fault set: refused",
    ),
];

impl EnvConfig {
    /// Builds a configuration from keyword arguments: `preset` first (default v0), then every other
    /// keyword in order, then the precedence rules of [`PRECEDENCE`], then [`EnvConfig::validated`].
    /// `None` keeps the preset's value, except for `motor_tau_range`, where it switches the draw off.
    pub fn from_keywords<'a>(items: impl IntoIterator<Item = (&'a str, &'a Value)> + Clone) -> Result<Self, Error> {
        let mut cfg = EnvConfig::default();
        for (name, v) in items.clone() {
            if name == "preset" && *v != Value::None {
                cfg = EnvConfig::preset(text(name, v)?)?;
            }
        }
        keywords::set_all(&mut cfg, items.clone(), false)?;
        let given = |key: &str| items.clone().into_iter().any(|(k, v)| k == key && *v != Value::None);
        let passed = |key: &str| items.clone().into_iter().any(|(k, _)| k == key);
        cfg.apply_precedence(given, passed)?;
        cfg.validated()
    }

    /// The rules of [`PRECEDENCE`]: a keyword the caller gave is applied over the preset's value of the
    /// keyword it competes with, and giving both is refused where they cannot both apply. `given(k)`: `k`
    /// was passed with a value other than None; `passed(k)`: `k` was passed at all.
    fn apply_precedence(&mut self, given: impl Fn(&str) -> bool, passed: impl Fn(&str) -> bool) -> Result<(), Error> {
        let taus = ["motor_tau", "cone_motor_tau", "rotor_motor_tau"];
        if let Some(tau) = taus.into_iter().find(|k| given(k)) {
            if given("motor_tau_range") {
                return Err(Error::invalid(
                    "motor_tau_range",
                    self.get("motor_tau_range").unwrap_or(Value::None),
                    format!(
                        "cannot be combined with {tau} = {}: the range draws both time constants per episode; \
                         pass one of the two (motor_tau_range=None switches the draw off)",
                        self.get(tau).unwrap_or(Value::None)
                    ),
                ));
            }
            self.actuators.motor_tau_range = None;
        }
        if passed("motor_tau_range") && !given("motor_tau_range") {
            self.actuators.motor_tau_range = None;
        }
        for (nominal, width) in RANDOMIZED {
            if given(nominal) && !passed(width) {
                self.set(width, &Value::Float(0.0))?;
            }
        }
        if given("fault_pattern_weights") && self.faults.failed_rotors != FailedRotors::Random {
            return Err(Error::invalid(
                "fault_pattern_weights",
                self.get("fault_pattern_weights").unwrap_or(Value::None),
                format!(
                    "applies only with failed_rotors='random', and failed_rotors is {}",
                    self.get("failed_rotors").unwrap_or(Value::None)
                ),
            ));
        }
        for (task, keywords) in [(Task::Track, &TRACK_KEYWORDS[..]), (Task::Land, &LAND_KEYWORDS[..])] {
            if self.task == task {
                continue;
            }
            if let Some(k) = keywords.iter().find(|k| given(k)) {
                return Err(Error::invalid(
                    *k,
                    self.get(k).unwrap_or(Value::None),
                    format!(
                        "applies only with task='{}', and task is {}",
                        task.name(),
                        self.get("task").unwrap_or(Value::None)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks every field once and derives the rate limits not given; the error names the first
    /// offending field, its value and what is allowed.
    pub fn validated(mut self) -> Result<Self, Error> {
        // The vehicle first, so that a bad mass or k_f is named itself, not as the NaN limits it
        // would derive.
        Params {
            cone_rate_max: self.cone_rate_max.unwrap_or(1.0),
            rotor_rate_max: self.rotor_rate_max.unwrap_or(1.0),
            ..self.params
        }
        .validate()?;
        let p = &mut self.params;
        let theta_c = fault_hover_cone_rate(p);
        let hover = hover_rotor_rates(p).1;
        if !(theta_c.is_finite() && hover.is_finite() && theta_c > 0.0 && hover > 0.0) {
            return Err(Error::invalid(
                "k_f",
                p.k_f,
                format!(
                    "with mass = {}, gravity = {} and phi = {}, the hover rates of eq. 29 and eq. 32-33 \
                     (sqrt(m·g / k_f) and up) must be finite and > 0: k_f must be > 0 and m·g / k_f finite",
                    num(p.mass),
                    num(p.gravity),
                    num(p.phi)
                ),
            ));
        }
        p.cone_rate_max = self.cone_rate_max.unwrap_or(2.0 * theta_c);
        p.rotor_rate_max = self.rotor_rate_max.unwrap_or(2.0 * hover);
        p.validate()?;
        if p.cone_rate_max < 1.5 * theta_c {
            return Err(Error::invalid(
                "cone_rate_max",
                p.cone_rate_max,
                format!("must be >= 1.5 x the fault-hover cone rate {theta_c:.1} rad/s"),
            ));
        }
        if p.rotor_rate_max < 1.5 * hover {
            return Err(Error::invalid(
                "rotor_rate_max",
                p.rotor_rate_max,
                format!("must be >= 1.5 x the hover rotor rate {hover:.1} rad/s"),
            ));
        }
        for (name, v, given) in [
            ("cone_rate_max", p.cone_rate_max, self.cone_rate_max),
            ("rotor_rate_max", p.rotor_rate_max, self.rotor_rate_max),
        ] {
            if v >= DIVERGENCE_BOUND {
                let source = if given.is_some() {
                    String::new()
                } else {
                    format!(
                        " (derived as 2 x the hover rate from mass = {}, gravity = {}, k_f = {}, phi = {})",
                        num(p.mass),
                        num(p.gravity),
                        num(p.k_f),
                        num(p.phi)
                    )
                };
                return Err(Error::invalid(
                    name,
                    v,
                    format!(
                        "must be < {DIVERGENCE_BOUND:e} rad/s, the bound beyond which a state counts as \
                         diverged{source}"
                    ),
                ));
            }
        }
        self.cone_rate_max = Some(p.cone_rate_max);
        self.rotor_rate_max = Some(p.rotor_rate_max);
        self.check_randomized_bounds()?;
        if self.substeps == 0 || self.substeps > MAX_SUBSTEPS {
            return Err(Error::invalid(
                "substeps",
                self.substeps,
                format!("must be in 1..={MAX_SUBSTEPS}"),
            ));
        }
        if !self.terminate_distance.is_finite() || self.terminate_distance <= 0.0 {
            return Err(Error::invalid(
                "terminate_distance",
                self.terminate_distance,
                "must be finite and > 0",
            ));
        }
        let reach = self.target.iter().fold(0.0f64, |a, v| a.max(v.abs())) + self.terminate_distance;
        if self.target.iter().any(|v| !v.is_finite()) || reach >= DIVERGENCE_BOUND {
            return Err(Error::invalid(
                "target",
                Value::List(self.target.iter().map(|v| Value::Float(*v)).collect()),
                format!(
                    "must be finite, with each component's magnitude plus terminate_distance ({}) below \
                     {DIVERGENCE_BOUND:e} m, the bound beyond which a state counts as diverged",
                    num(self.terminate_distance)
                ),
            ));
        }
        self.check_fault_window()?;
        if !(0.0..=1.0).contains(&self.fault_at_start_probability) {
            return Err(Error::invalid(
                "fault_at_start_probability",
                self.fault_at_start_probability,
                "must lie in [0, 1]",
            ));
        }
        self.faults.validate()?;
        if let Some(r) = self.actuators.motor_tau_range {
            check_range("motor_tau_range", r, false)?;
        }
        self.latency.validate(self.substeps, self.params.dt)?;
        if self.action_history > MAX_ACTION_HISTORY {
            return Err(Error::invalid(
                "action_history",
                self.action_history,
                format!("must be in 0..={MAX_ACTION_HISTORY}"),
            ));
        }
        self.sensors.validate()?;
        self.randomization.validate()?;
        self.disturbances.validate()?;
        self.track.validate()?;
        self.land.validate()?;
        self.reward.validate()?;
        Ok(self)
    }

    /// The fault window: finite, ordered, holding a control-step instant, and (with an episode length,
    /// in `fault_injection` with mid-flight faults) ending inside the episode.
    fn check_fault_window(&self) -> Result<(), Error> {
        let (t0, t1) = self.fault_window;
        let control_dt = self.control_dt();
        let shown = format!("({}, {})", num(t0), num(t1));
        if !(t0.is_finite() && t1.is_finite()) || t0 < 0.0 || t1 < t0 {
            return Err(Error::invalid(
                "fault_window",
                shown,
                "must be finite with 0 <= start <= end",
            ));
        }
        let (first, last) = self.fault_steps();
        if last < first {
            return Err(Error::invalid(
                "fault_window",
                shown,
                format!(
                    "must contain a control-step instant, a multiple of the control period substeps·dt = \
                     {} x {} = {} s",
                    self.substeps,
                    num(self.params.dt),
                    num(control_dt)
                ),
            ));
        }
        let mid_flight = self.mode == Mode::FaultInjection && self.fault_at_start_probability < 1.0;
        if mid_flight && self.max_steps > 0 && last >= self.max_steps as f64 {
            return Err(Error::invalid(
                "fault_window",
                shown,
                format!(
                    "must end before the episode does: max_episode_steps = {} control steps of substeps·dt \
                     = {} x {} s end it at {} s, and a fault drawn later would never strike",
                    self.max_steps,
                    self.substeps,
                    num(self.params.dt),
                    num(self.max_steps as f64 * control_dt)
                ),
            ));
        }
        Ok(())
    }

    /// The first and last control steps inside the fault window (as floats, so that no window overflows).
    pub(super) fn fault_steps(&self) -> (f64, f64) {
        let dtc = self.control_dt();
        (
            (self.fault_window.0 / dtc - 1e-9).ceil(),
            (self.fault_window.1 / dtc + 1e-9).floor(),
        )
    }

    /// Every draw of the randomised parameters is a valid vehicle: both ends of the draws, nominal·(1 ± r),
    /// pass the checks of the nominal parameters.
    fn check_randomized_bounds(&self) -> Result<(), Error> {
        for side in [-1.0, 1.0] {
            if let Err(e) = self.randomization.bound(&self.params, side).validate() {
                let (field, width) = RANDOMIZED
                    .iter()
                    .find(|(f, _)| e.field().starts_with(f))
                    .map_or(("a randomised parameter", "randomize_*"), |(f, w)| (*f, *w));
                return Err(Error::invalid(
                    width,
                    self.get(width).unwrap_or(Value::None),
                    format!("draws {field} around its nominal value to an invalid vehicle: {e}"),
                ));
            }
        }
        Ok(())
    }

    /// The time of the episode [s] after `physics_steps` physics steps (the reference's clock).
    pub fn time_at(&self, physics_steps: usize) -> f64 {
        physics_steps as f64 * self.params.dt
    }

    /// Control period [s].
    pub fn control_dt(&self) -> f64 {
        self.params.dt * self.substeps as f64
    }

    /// Observation bound on each position-error component [m].
    pub fn position_bound(&self) -> f64 {
        2.0 * self.terminate_distance
    }

    /// Whether each episode draws its own vehicle (randomised parameters or motor time constants), and so
    /// needs a model of its own.
    pub fn randomizes_model(&self) -> bool {
        self.randomization.is_active() || self.actuators.motor_tau_range.is_some()
    }
}
