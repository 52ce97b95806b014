//! The task configuration: one struct with named fields and documented defaults, the presets of
//! `QuadCone-v0` and `QuadCone-v1`, its keyword interface (every Python keyword argument is set and
//! checked here, once) and its validation.

use crate::analysis::{fault_hover_cone_rate, hover_rotor_rates};
use crate::params::{check_range, num, Error, Params, Shown, SCALAR_FIELDS};

use super::delay::MAX_DELAY_CONTROL_STEPS;
use super::disturbances::{Disturbances, MAX_GUSTS};
use super::faults::{FailedRotors, Faults};
use super::layout::ObservationLayout;
use super::observe::DIVERGENCE_BOUND;
use super::randomize::Randomization;
use super::sensors::{Sensors, SENSOR_GROUPS};

/// Episode length of the registered envs, in control steps (10 s at 100 Hz); the core itself truncates at
/// `max_steps`, which the Python envs set from it.
pub const EPISODE_STEPS: u32 = 1000;

/// Most physics steps per control step.
pub const MAX_SUBSTEPS: usize = 10_000;

/// Rotor-motor schedule of the task: when the faults of [`Faults`] strike.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// No fault for the whole episode.
    Healthy,
    /// The faults are present from the first step; arms whose rotor motor failed start at the
    /// fault-hover cone rate.
    RotorLoss,
    /// Healthy hover at the start; the faults strike at an instant drawn inside the fault window (or,
    /// with probability `fault_at_start_probability`, from the first step).
    FaultInjection,
}

impl Mode {
    pub const NAMES: [&'static str; 3] = ["healthy", "rotor_loss", "fault_injection"];

    pub fn parse(name: &str) -> Result<Self, Error> {
        match name {
            "healthy" => Ok(Mode::Healthy),
            "rotor_loss" => Ok(Mode::RotorLoss),
            "fault_injection" => Ok(Mode::FaultInjection),
            _ => Err(Error::invalid(
                "mode",
                format!("{name:?}"),
                "must be one of 'healthy', 'rotor_loss', 'fault_injection'",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        Mode::NAMES[self as usize]
    }
}

/// How the batched step resets finished environments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autoreset {
    /// Never: the caller resets.
    Disabled,
    /// Gymnasium's default: the step after a terminal one resets that environment and ignores its action.
    NextStep,
    /// Stable-baselines3's: a terminal step resets at once; the terminal observation is kept apart.
    SameStep,
}

impl Autoreset {
    pub fn parse(name: &str) -> Result<Self, Error> {
        match name {
            "disabled" => Ok(Autoreset::Disabled),
            "next_step" => Ok(Autoreset::NextStep),
            "same_step" => Ok(Autoreset::SameStep),
            _ => Err(Error::invalid(
                "autoreset",
                format!("{name:?}"),
                "must be 'disabled', 'next_step' or 'same_step'",
            )),
        }
    }
}

/// Actuator realism: a per-episode motor time constant and an actuation delay.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuators {
    /// Range [s] from which each episode draws the cone-motor and the rotor-motor time constants
    /// (independently, uniform); `None` keeps the nominal `cone_motor_tau`/`rotor_motor_tau`
    /// (default: `None`; v1: 10-50 ms).
    pub motor_tau_range: Option<(f64, f64)>,
    /// Actuation delay in physics steps: a command takes effect this many physics steps after the
    /// control step that issued it (default: 0, at most 10 control steps).
    pub delay_steps: usize,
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
    pub faults: Faults,
    pub actuators: Actuators,
    pub sensors: Sensors,
    pub randomization: Randomization,
    pub disturbances: Disturbances,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            mode: Mode::Healthy,
            params: Params::default(),
            cone_rate_max: None,
            rotor_rate_max: None,
            substeps: 10,
            target: [0.0, 0.0, 1.0],
            fault_window: (1.0, 5.0),
            fault_at_start_probability: 0.0,
            max_steps: 0,
            terminate_distance: 2.0,
            allow_reverse_cone: false,
            observation: ObservationLayout::V0,
            faults: Faults::default(),
            actuators: Actuators::default(),
            sensors: Sensors::default(),
            randomization: Randomization::default(),
            disturbances: Disturbances::default(),
        }
    }
}

/// A keyword argument's value, as it arrives from Python.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    None,
    Bool(bool),
    Int(i64),
    /// An int beyond the range of `i64`, as its decimal digits.
    BigInt(String),
    Float(f64),
    Text(String),
    List(Vec<Value>),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::None => write!(f, "None"),
            Value::Bool(b) => write!(f, "{}", if *b { "True" } else { "False" }),
            Value::Int(i) => write!(f, "{i}"),
            Value::BigInt(digits) => write!(f, "{digits}"),
            Value::Float(x) => write!(f, "{}", num(*x)),
            Value::Text(s) => write!(f, "{s:?}"),
            Value::List(v) => {
                write!(f, "(")?;
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{x}")?;
                }
                write!(f, ")")
            }
        }
    }
}

impl Shown for Value {
    fn shown(&self) -> String {
        self.to_string()
    }
}

fn real(name: &str, v: &Value) -> Result<f64, Error> {
    match v {
        Value::Int(i) => Ok(*i as f64),
        // Decimal digits always parse (to infinity beyond f64's range, which the range checks refuse).
        Value::BigInt(digits) => Ok(digits.parse().unwrap_or(f64::INFINITY)),
        Value::Float(x) => Ok(*x),
        _ => Err(Error::type_error(name, v, "a real number")),
    }
}

fn reals<const N: usize>(name: &str, v: &Value) -> Result<[f64; N], Error> {
    match v {
        Value::List(items) if items.len() == N => {
            let mut out = [0.0; N];
            for (o, x) in out.iter_mut().zip(items) {
                *o = real(name, x)?;
            }
            Ok(out)
        }
        Value::List(items) => Err(Error::invalid(
            name,
            v,
            format!("must have {N} entries, got {}", items.len()),
        )),
        _ => Err(Error::type_error(name, v, &format!("a sequence of {N} real numbers"))),
    }
}

fn boolean(name: &str, v: &Value) -> Result<bool, Error> {
    match v {
        Value::Bool(b) => Ok(*b),
        _ => Err(Error::type_error(name, v, "a bool")),
    }
}

fn text<'a>(name: &str, v: &'a Value) -> Result<&'a str, Error> {
    match v {
        Value::Text(s) => Ok(s),
        _ => Err(Error::type_error(name, v, "a string")),
    }
}

/// An int in `min..=max`.
fn int_in(name: &str, v: &Value, min: i64, max: i64) -> Result<usize, Error> {
    match v {
        Value::Int(i) if (min..=max).contains(i) => Ok(*i as usize),
        Value::Int(_) | Value::BigInt(_) => Err(Error::invalid(name, v, format!("must be an int in {min}..={max}"))),
        _ => Err(Error::type_error(name, v, "an int")),
    }
}

/// A set of arms given as arm numbers 1-4.
fn arms(name: &str, v: &Value) -> Result<[bool; 4], Error> {
    let items = match v {
        Value::List(items) => items,
        Value::Int(_) => return arms(name, &Value::List(vec![v.clone()])),
        _ => return Err(Error::type_error(name, v, "a sequence of arm numbers 1-4")),
    };
    let mut set = [false; 4];
    for x in items {
        match x {
            Value::Int(i) if (1..=4).contains(i) => set[*i as usize - 1] = true,
            _ => return Err(Error::invalid(name, v, "arm numbers must be 1, 2, 3 or 4")),
        }
    }
    Ok(set)
}

/// A (low, high) pair of finite reals with `0 <= low <= high` (`0 < low` when `positive`).
fn range(name: &str, v: &Value, positive: bool) -> Result<(f64, f64), Error> {
    let [lo, hi] = reals::<2>(name, v)?;
    check_range(name, (lo, hi), positive)?;
    Ok((lo, hi))
}

/// The keyword arguments of [`EnvConfig::set`] beyond the physics fields of [`Params`]
/// ([`SCALAR_FIELDS`] and `body_inertia`): name, unit and meaning (the env's docstring table is built
/// from this list and the presets' values).
pub const KEYWORD_DOCS: &[(&str, &str, &str)] = &[
    (
        "preset",
        "-",
        "`\"v0\"` or `\"v1\"`: the defaults everything else overrides",
    ),
    (
        "mode",
        "-",
        "`\"healthy\"`, `\"rotor_loss\"` or `\"fault_injection\"`: when the faults strike",
    ),
    ("phi", "rad", "cone angle φ, in [0, π/4)"),
    ("target", "m", "target position"),
    ("fault_window", "s", "window of the fault instant (`fault_injection`)"),
    (
        "fault_at_start_probability",
        "-",
        "`fault_injection`: probability of faults from the first step instead",
    ),
    (
        "failed_rotors",
        "-",
        "rotor motors that fail: `\"all\"`, `\"none\"`, arm numbers 1-4, or `\"random\"`",
    ),
    (
        "fault_pattern_weights",
        "-",
        "`\"random\"`: weights of none, single, opposite, adjacent, triple, all",
    ),
    (
        "rotor_effectiveness",
        "-",
        "fraction of the commanded rate each rotor motor delivers after the fault",
    ),
    (
        "stuck_cones",
        "-",
        "arm numbers whose cone motor stops at the fault (angle frozen)",
    ),
    ("motor_tau", "s", "first-order time constant of all motors; 0 = ideal"),
    ("cone_motor_tau", "s", "cone motors' time constant"),
    ("rotor_motor_tau", "s", "rotor motors' time constant"),
    (
        "motor_tau_range",
        "s",
        "(low, high): both time constants drawn per episode, uniform",
    ),
    (
        "action_delay",
        "physics steps",
        "actuation delay, at most 10 control steps",
    ),
    ("noise_position", "m", "sensor noise std, position"),
    ("noise_velocity", "m/s", "sensor noise std, velocity"),
    (
        "noise_attitude",
        "rad",
        "sensor noise std, attitude (a rotation about each body axis)",
    ),
    ("noise_body_rates", "rad/s", "sensor noise std, body rates"),
    ("noise_cone_angles", "rad", "sensor noise std, cone angles"),
    ("noise_motor_rates", "rad/s", "sensor noise std, motor rates"),
    ("bias_position", "m", "std of the per-episode sensor bias, position"),
    ("bias_velocity", "m/s", "std of the per-episode sensor bias, velocity"),
    ("bias_attitude", "rad", "std of the per-episode sensor bias, attitude"),
    (
        "bias_body_rates",
        "rad/s",
        "std of the per-episode sensor bias, body rates",
    ),
    (
        "bias_cone_angles",
        "rad",
        "std of the per-episode sensor bias, cone angles",
    ),
    (
        "bias_motor_rates",
        "rad/s",
        "std of the per-episode sensor bias, motor rates",
    ),
    (
        "randomize_mass",
        "-",
        "relative half-width of the per-episode draw of the mass",
    ),
    (
        "randomize_inertia",
        "-",
        "relative half-width of each body inertia's draw",
    ),
    ("randomize_k_f", "-", "relative half-width of the draw of k_f"),
    ("randomize_k_m", "-", "relative half-width of the draw of k_m"),
    (
        "randomize_arm_length",
        "-",
        "relative half-width of the draw of the arm length",
    ),
    ("wind_max", "m·g", "largest steady horizontal wind force"),
    (
        "gust_max",
        "m·g",
        "largest gust force (1 − cos pulses, direction uniform)",
    ),
    ("gust_moment_max", "N·m", "largest gust moment"),
    ("gusts", "-", "gusts per episode, at most 4"),
    ("gust_duration", "s", "(low, high) of a gust's duration"),
    ("disturbance_horizon", "s", "span over which gust onsets are drawn"),
    ("terminate_distance", "m", "termination distance from the target"),
    (
        "allow_reverse_cone",
        "-",
        "failed rotors: cone motors may also spin backwards",
    ),
    ("substeps", "-", "physics steps (of `dt`) per control step"),
    ("observation", "-", "`\"v0\"` (35 entries) or `\"v1\"` (38)"),
];

/// The physics fields that domain randomisation draws per episode, each with its half-width keyword.
pub const RANDOMIZED: [(&str, &str); 5] = [
    ("mass", "randomize_mass"),
    ("body_inertia", "randomize_inertia"),
    ("k_f", "randomize_k_f"),
    ("k_m", "randomize_k_m"),
    ("arm_length", "randomize_arm_length"),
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
        "failed_rotors",
        "fault_pattern_weights",
        "the weights apply only to failed_rotors='random'; weights with any other fault set: refused",
    ),
];

impl EnvConfig {
    /// The realistic preset of `QuadCone-v1` (see the Python env's docstring for the figures' sources):
    /// a random fault pattern at the start or mid-flight, motor lag drawn in [10, 50] ms,
    /// motion-capture and IMU sensor noise, ±15 % on mass, inertia, k_f and k_m, gusts up to 0.5·m·g.
    pub fn v1() -> Self {
        EnvConfig {
            mode: Mode::FaultInjection,
            fault_at_start_probability: 0.5,
            observation: ObservationLayout::V1,
            faults: Faults {
                failed_rotors: FailedRotors::Random,
                ..Faults::default()
            },
            actuators: Actuators {
                motor_tau_range: Some((0.01, 0.05)),
                delay_steps: 0,
            },
            sensors: Sensors::v1(),
            randomization: Randomization {
                mass: 0.15,
                inertia: 0.15,
                k_f: 0.15,
                k_m: 0.15,
                arm_length: 0.0,
            },
            disturbances: Disturbances {
                gust_max: 0.5,
                ..Disturbances::default()
            },
            ..EnvConfig::default()
        }
    }

    /// A preset by name: `"v0"` (the default) or `"v1"`.
    pub fn preset(name: &str) -> Result<Self, Error> {
        match name {
            "v0" => Ok(EnvConfig::default()),
            "v1" => Ok(EnvConfig::v1()),
            _ => Err(Error::invalid("preset", format!("{name:?}"), "must be 'v0' or 'v1'")),
        }
    }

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
        // motor_tau sets both time constants; the specific ones override it whatever the order.
        for (name, v) in items.clone() {
            if name == "motor_tau" {
                cfg.set(name, v)?;
            }
        }
        for (name, v) in items.clone() {
            if name != "preset" && name != "motor_tau" {
                cfg.set(name, v)?;
            }
        }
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
        Ok(())
    }

    /// Sets one keyword argument (a physics field of [`Params`] or one of [`KEYWORD_DOCS`]). An unknown name
    /// is [`Error::Unknown`], a value of the wrong kind [`Error::Type`], a bad value [`Error::Invalid`];
    /// ranges that depend on other fields are checked by [`EnvConfig::validated`].
    pub fn set(&mut self, name: &str, v: &Value) -> Result<(), Error> {
        if *v == Value::None {
            return Ok(());
        }
        // The ranges of the sensor and disturbance figures are checked by `validated`, with the others.
        if let Some(g) = name
            .strip_prefix("noise_")
            .and_then(|g| SENSOR_GROUPS.iter().position(|x| *x == g))
        {
            self.sensors.noise[g] = real(name, v)?;
            return Ok(());
        }
        if let Some(g) = name
            .strip_prefix("bias_")
            .and_then(|g| SENSOR_GROUPS.iter().position(|x| *x == g))
        {
            self.sensors.bias[g] = real(name, v)?;
            return Ok(());
        }
        match name {
            "preset" => {
                text(name, v)?;
            }
            "mode" => self.mode = Mode::parse(text(name, v)?)?,
            "cone_rate_max" => self.cone_rate_max = Some(real(name, v)?),
            "rotor_rate_max" => self.rotor_rate_max = Some(real(name, v)?),
            "motor_tau" => {
                let t = real(name, v)?;
                self.params.cone_motor_tau = t;
                self.params.rotor_motor_tau = t;
            }
            "body_inertia" => self.params.body_inertia = reals::<3>(name, v)?,
            "target" => self.target = reals::<3>(name, v)?,
            "fault_window" => {
                let [a, b] = reals::<2>(name, v)?;
                self.fault_window = (a, b);
            }
            "fault_at_start_probability" => self.fault_at_start_probability = real(name, v)?,
            "terminate_distance" => self.terminate_distance = real(name, v)?,
            "allow_reverse_cone" => self.allow_reverse_cone = boolean(name, v)?,
            "substeps" => self.substeps = int_in(name, v, 1, MAX_SUBSTEPS as i64)?,
            "observation" => self.observation = ObservationLayout::parse(text(name, v)?)?,
            "failed_rotors" => {
                self.faults.failed_rotors = match v {
                    Value::Text(s) => match s.as_str() {
                        "all" => FailedRotors::Arms([true; 4]),
                        "none" => FailedRotors::Arms([false; 4]),
                        "random" => FailedRotors::Random,
                        _ => {
                            return Err(Error::invalid(
                                name,
                                v,
                                "must be 'all', 'none', 'random' or a sequence of arm numbers 1-4",
                            ))
                        }
                    },
                    _ => FailedRotors::Arms(arms(name, v)?),
                }
            }
            // Their ranges are checked with the other faults' by `validated`.
            "fault_pattern_weights" => self.faults.pattern_weights = reals::<6>(name, v)?,
            "rotor_effectiveness" => self.faults.rotor_effectiveness = reals::<4>(name, v)?,
            "stuck_cones" => self.faults.stuck_cones = arms(name, v)?,
            "motor_tau_range" => self.actuators.motor_tau_range = Some(range(name, v, false)?),
            // Bounded by the delay line's length, MAX_DELAY_CONTROL_STEPS · substeps, in `validated`.
            "action_delay" => self.actuators.delay_steps = int_in(name, v, 0, i64::MAX)?,
            "randomize_mass" => self.randomization.mass = real(name, v)?,
            "randomize_inertia" => self.randomization.inertia = real(name, v)?,
            "randomize_k_f" => self.randomization.k_f = real(name, v)?,
            "randomize_k_m" => self.randomization.k_m = real(name, v)?,
            "randomize_arm_length" => self.randomization.arm_length = real(name, v)?,
            "wind_max" => self.disturbances.wind_max = real(name, v)?,
            "gust_max" => self.disturbances.gust_max = real(name, v)?,
            "gust_moment_max" => self.disturbances.gust_moment_max = real(name, v)?,
            "gusts" => self.disturbances.gusts = int_in(name, v, 0, MAX_GUSTS as i64)?,
            "gust_duration" => self.disturbances.gust_duration = range(name, v, true)?,
            "disturbance_horizon" => self.disturbances.horizon = real(name, v)?,
            _ => {
                let Some(slot) = self.params.scalar_mut(name) else {
                    return Err(Error::Unknown {
                        name: name.to_string(),
                        allowed: format!(
                            "{}, or a physics parameter: {}, body_inertia",
                            KEYWORD_DOCS.iter().map(|k| k.0).collect::<Vec<_>>().join(", "),
                            SCALAR_FIELDS.join(", ")
                        ),
                    });
                };
                *slot = real(name, v)?;
            }
        }
        Ok(())
    }

    /// The current value of a keyword argument of [`KEYWORD_DOCS`] or a physics field (for the docs and
    /// `info`); `None` for an unknown name.
    pub fn get(&self, name: &str) -> Option<Value> {
        let f = Value::Float;
        let list = |v: &[f64]| Value::List(v.iter().map(|x| Value::Float(*x)).collect());
        let arms = |a: &[bool; 4]| Value::List((0..4).filter(|k| a[*k]).map(|k| Value::Int(k as i64 + 1)).collect());
        if let Some(g) = name
            .strip_prefix("noise_")
            .and_then(|g| SENSOR_GROUPS.iter().position(|x| *x == g))
        {
            return Some(f(self.sensors.noise[g]));
        }
        if let Some(g) = name
            .strip_prefix("bias_")
            .and_then(|g| SENSOR_GROUPS.iter().position(|x| *x == g))
        {
            return Some(f(self.sensors.bias[g]));
        }
        Some(match name {
            "preset" => Value::None,
            "mode" => Value::Text(self.mode.name().to_string()),
            "cone_rate_max" => self.cone_rate_max.map_or(Value::None, f),
            "rotor_rate_max" => self.rotor_rate_max.map_or(Value::None, f),
            "motor_tau" => {
                if self.params.cone_motor_tau == self.params.rotor_motor_tau {
                    f(self.params.cone_motor_tau)
                } else {
                    Value::None
                }
            }
            "body_inertia" => list(&self.params.body_inertia),
            "target" => list(&self.target),
            "fault_window" => list(&[self.fault_window.0, self.fault_window.1]),
            "fault_at_start_probability" => f(self.fault_at_start_probability),
            "terminate_distance" => f(self.terminate_distance),
            "allow_reverse_cone" => Value::Bool(self.allow_reverse_cone),
            "substeps" => Value::Int(self.substeps as i64),
            "observation" => Value::Text(self.observation.name().to_string()),
            "failed_rotors" => match self.faults.failed_rotors {
                FailedRotors::Random => Value::Text("random".to_string()),
                FailedRotors::Arms([true, true, true, true]) => Value::Text("all".to_string()),
                FailedRotors::Arms([false, false, false, false]) => Value::Text("none".to_string()),
                FailedRotors::Arms(a) => arms(&a),
            },
            "fault_pattern_weights" => list(&self.faults.pattern_weights),
            "rotor_effectiveness" => list(&self.faults.rotor_effectiveness),
            "stuck_cones" => arms(&self.faults.stuck_cones),
            "motor_tau_range" => self
                .actuators
                .motor_tau_range
                .map_or(Value::None, |(a, b)| list(&[a, b])),
            "action_delay" => Value::Int(self.actuators.delay_steps as i64),
            "randomize_mass" => f(self.randomization.mass),
            "randomize_inertia" => f(self.randomization.inertia),
            "randomize_k_f" => f(self.randomization.k_f),
            "randomize_k_m" => f(self.randomization.k_m),
            "randomize_arm_length" => f(self.randomization.arm_length),
            "wind_max" => f(self.disturbances.wind_max),
            "gust_max" => f(self.disturbances.gust_max),
            "gust_moment_max" => f(self.disturbances.gust_moment_max),
            "gusts" => Value::Int(self.disturbances.gusts as i64),
            "gust_duration" => list(&[self.disturbances.gust_duration.0, self.disturbances.gust_duration.1]),
            "disturbance_horizon" => f(self.disturbances.horizon),
            _ => {
                let mut p = self.params;
                return p.scalar_mut(name).map(|v| f(*v));
            }
        })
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
        let max_delay = MAX_DELAY_CONTROL_STEPS * self.substeps;
        if self.actuators.delay_steps > max_delay {
            return Err(Error::invalid(
                "action_delay",
                self.actuators.delay_steps,
                format!(
                    "must be <= {max_delay} physics steps ({} control steps)",
                    MAX_DELAY_CONTROL_STEPS
                ),
            ));
        }
        self.sensors.validate()?;
        self.randomization.validate()?;
        self.disturbances.validate()?;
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
