//! Every keyword argument of the env core, declared once in [`KEYWORDS`]: its name, its Python type
//! (for the stubs), unit and meaning (for the docs), whether the simulator takes it too (a physics
//! parameter), and the configuration field it sets and reads. `EnvConfig::set`/`get`, the unknown-keyword
//! message, the env's docstring table and the stubs of `_core.pyi` are all made from this table; the v0
//! and v1 defaults are `get` on the presets.

use crate::params::{Error, Params};

use crate::env::disturbances::MAX_GUSTS;
use crate::env::faults::FailedRotors;
use crate::env::layout::ObservationLayout;

use crate::env::task::{ReferenceFamily, Task, MAX_PREVIEW};

use super::values::{arms, boolean, int_in, range, real, reals, reals_up_to, text, Value};
use super::{EnvConfig, Mode, MAX_SUBSTEPS};

/// One keyword argument.
pub struct Keyword {
    pub name: &'static str,
    /// The Python type of its value (the stubs add `| None`, which keeps the preset's value).
    pub ty: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
    /// A physics parameter: taken by the simulator (`QuadConeSim`, the closed forms) as well as the env.
    pub physics: bool,
    /// Sets the field from a value other than `Value::None` (the name is the one to show in errors).
    pub set: fn(&mut EnvConfig, &str, &Value) -> Result<(), Error>,
    /// The field's current value.
    pub get: fn(&EnvConfig) -> Value,
}

/// A real field of the configuration.
macro_rules! real {
    ($name:literal, $unit:literal, $meaning:literal, $($field:ident).+) => {
        Keyword {
            name: $name,
            ty: "float",
            unit: $unit,
            meaning: $meaning,
            physics: false,
            set: |c, n, v| {
                c.$($field).+ = real(n, v)?;
                Ok(())
            },
            get: |c| Value::Float(c.$($field).+),
        }
    };
}

/// A real physics parameter, a field of [`Params`].
macro_rules! physics {
    ($name:literal, $unit:literal, $meaning:literal, $field:ident) => {
        Keyword {
            physics: true,
            ..real!($name, $unit, $meaning, params.$field)
        }
    };
}

/// A sensor figure: `noise` or `bias` of one of the groups of `sensors::SENSOR_GROUPS`.
macro_rules! sensor {
    ($name:literal, $unit:literal, $meaning:literal, $kind:ident[$group:literal]) => {
        Keyword {
            name: $name,
            ty: "float",
            unit: $unit,
            meaning: $meaning,
            physics: false,
            set: |c, n, v| {
                c.sensors.$kind[$group] = real(n, v)?;
                Ok(())
            },
            get: |c| Value::Float(c.sensors.$kind[$group]),
        }
    };
}

/// A keyword with a conversion of its own: `set` converts `v` (named `n` in errors) and assigns.
macro_rules! keyword {
    ($name:literal, $ty:literal, $unit:literal, $meaning:literal, physics: $physics:literal,
     set: |$c:ident, $n:ident, $v:ident| $set:expr, get: |$g:ident| $get:expr $(,)?) => {
        Keyword {
            name: $name,
            ty: $ty,
            unit: $unit,
            meaning: $meaning,
            physics: $physics,
            set: |$c, $n, $v| {
                $set;
                Ok(())
            },
            get: |$g| $get,
        }
    };
}

/// An optional (low, high) range of the configuration: `None` until given (its draw off).
macro_rules! optional_range {
    ($name:literal, $unit:literal, $meaning:literal, $($field:ident).+) => {
        keyword!($name, "Sequence[float]", $unit, $meaning, physics: false,
            set: |c, n, v| c.$($field).+ = Some(range(n, v)?),
            get: |c| c.$($field).+.map_or(Value::None, |(a, b)| Value::reals(&[a, b])))
    };
}

fn option(x: Option<f64>) -> Value {
    x.map_or(Value::None, Value::Float)
}

/// Every keyword argument, in the order of the docs. (One declaration per entry, laid out by hand:
/// rustfmt does not format macro arguments of this shape.)
#[rustfmt::skip]
pub static KEYWORDS: &[Keyword] = &[
    keyword!("preset", r#"Literal["v0", "v1"]"#, "-", "`\"v0\"` or `\"v1\"`: the defaults everything else overrides",
        physics: false,
        // Applied first, by `EnvConfig::from_keywords`; here only its type is checked.
        set: |_c, n, v| text(n, v)?, get: |_c| Value::None),
    keyword!("mode", r#"Literal["healthy", "rotor_loss", "fault_injection"]"#, "-",
        "`\"healthy\"`, `\"rotor_loss\"` or `\"fault_injection\"`: when the faults strike", physics: false,
        set: |c, n, v| c.mode = Mode::parse(text(n, v)?)?, get: |c| Value::text(c.mode.name())),
    physics!("phi", "rad", "cone angle φ, in [0, π/4)", phi),
    keyword!("target", "Sequence[float]", "m", "target position", physics: false,
        set: |c, n, v| c.target = reals::<3>(n, v)?, get: |c| Value::reals(&c.target)),
    keyword!("fault_window", "Sequence[float]", "s", "window of the fault instant (`fault_injection`)",
        physics: false,
        set: |c, n, v| c.fault_window = range(n, v)?,
        get: |c| Value::reals(&[c.fault_window.0, c.fault_window.1])),
    real!("fault_at_start_probability", "-", "`fault_injection`: probability of faults from the first step instead",
        fault_at_start_probability),
    keyword!("failed_rotors", r#"Literal["all", "none", "random"] | int | Sequence[int]"#, "-",
        "rotor motors that fail: `\"all\"`, `\"none\"`, arm numbers 1-4, or `\"random\"`", physics: false,
        set: |c, n, v| c.faults.failed_rotors = failed_rotors(n, v)?,
        get: |c| match c.faults.failed_rotors {
            FailedRotors::Random => Value::text("random"),
            FailedRotors::Arms([true, true, true, true]) => Value::text("all"),
            FailedRotors::Arms([false, false, false, false]) => Value::text("none"),
            FailedRotors::Arms(a) => Value::arms(&a),
        }),
    // The ranges of the faults are checked together by `Faults::validate`.
    keyword!("fault_pattern_weights", "Sequence[float]", "-",
        "`\"random\"`: weights of none, single, opposite, adjacent, triple, all", physics: false,
        set: |c, n, v| c.faults.pattern_weights = reals::<6>(n, v)?,
        get: |c| Value::reals(&c.faults.pattern_weights)),
    keyword!("rotor_effectiveness", "Sequence[float]", "-",
        "fraction of the commanded rate each rotor motor delivers after the fault", physics: false,
        set: |c, n, v| c.faults.rotor_effectiveness = reals::<4>(n, v)?,
        get: |c| Value::reals(&c.faults.rotor_effectiveness)),
    keyword!("stuck_cones", "int | Sequence[int]", "-", "arm numbers whose cone motor stops at the fault (angle frozen)",
        physics: false,
        set: |c, n, v| c.faults.stuck_cones = arms(n, v)?, get: |c| Value::arms(&c.faults.stuck_cones)),
    // Applied before the other keywords by `EnvConfig::from_keywords`, so that the specific time constants
    // override it whatever the order.
    keyword!("motor_tau", "float", "s", "first-order time constant of all motors; 0 = ideal", physics: true,
        set: |c, n, v| {
            let t = real(n, v)?;
            c.params.cone_motor_tau = t;
            c.params.rotor_motor_tau = t;
        },
        get: |c| {
            let p = &c.params;
            if p.cone_motor_tau == p.rotor_motor_tau { Value::Float(p.cone_motor_tau) } else { Value::None }
        }),
    physics!("cone_motor_tau", "s", "cone motors' time constant", cone_motor_tau),
    physics!("rotor_motor_tau", "s", "rotor motors' time constant", rotor_motor_tau),
    // Passing None switches the draw off (`EnvConfig::from_keywords`); the range is checked by `validated`.
    optional_range!("motor_tau_range", "s", "(low, high): both time constants drawn per episode, uniform",
        actuators.motor_tau_range),
    // The delays and their ranges are bounded by the delay line's length, MAX_DELAY_CONTROL_STEPS · substeps,
    // and a range refused beside a fixed delay, by `Latency::validate`.
    keyword!("action_delay", "int", "physics steps", "actuation delay, at most 10 control steps", physics: false,
        set: |c, n, v| c.latency.action = int_in(n, v, 0, i64::MAX)?,
        get: |c| Value::Int(c.latency.action as i64)),
    optional_range!("action_delay_range", "s",
        "(low, high): actuation delay drawn per episode, uniform over the physics steps in it", latency.action_range),
    keyword!("observation_delay", "int", "physics steps",
        "observation delay: the observation sensed this long ago, at most 10 control steps", physics: false,
        set: |c, n, v| c.latency.observation = int_in(n, v, 0, i64::MAX)?,
        get: |c| Value::Int(c.latency.observation as i64)),
    optional_range!("observation_delay_range", "s",
        "(low, high): observation delay drawn per episode, uniform over the physics steps in it",
        latency.observation_range),
    // The sensor, randomisation and disturbance figures are checked by `validated`, with the others.
    sensor!("noise_position", "m", "sensor noise std, position", noise[0]),
    sensor!("noise_velocity", "m/s", "sensor noise std, velocity", noise[1]),
    sensor!("noise_attitude", "rad", "sensor noise std, attitude (a rotation about each body axis)", noise[2]),
    sensor!("noise_body_rates", "rad/s", "sensor noise std, body rates", noise[3]),
    sensor!("noise_cone_angles", "rad", "sensor noise std, cone angles", noise[4]),
    sensor!("noise_motor_rates", "rad/s", "sensor noise std, motor rates", noise[5]),
    sensor!("bias_position", "m", "std of the per-episode sensor bias, position", bias[0]),
    sensor!("bias_velocity", "m/s", "std of the per-episode sensor bias, velocity", bias[1]),
    sensor!("bias_attitude", "rad", "std of the per-episode sensor bias, attitude", bias[2]),
    sensor!("bias_body_rates", "rad/s", "std of the per-episode sensor bias, body rates", bias[3]),
    sensor!("bias_cone_angles", "rad", "std of the per-episode sensor bias, cone angles", bias[4]),
    sensor!("bias_motor_rates", "rad/s", "std of the per-episode sensor bias, motor rates", bias[5]),
    real!("randomize_mass", "-", "relative half-width of the per-episode draw of the mass", randomization.mass),
    real!("randomize_inertia", "-", "relative half-width of each body inertia's draw", randomization.inertia),
    real!("randomize_k_f", "-", "relative half-width of the draw of k_f", randomization.k_f),
    real!("randomize_k_m", "-", "relative half-width of the draw of k_m", randomization.k_m),
    real!("randomize_arm_length", "-", "relative half-width of the draw of the arm length", randomization.arm_length),
    real!("wind_max", "m·g", "largest steady horizontal wind force", disturbances.wind_max),
    real!("gust_max", "m·g", "largest gust force (1 − cos pulses, direction uniform)", disturbances.gust_max),
    real!("gust_moment_max", "N·m", "largest gust moment", disturbances.gust_moment_max),
    keyword!("gusts", "int", "-", "gusts per episode, at most 4", physics: false,
        set: |c, n, v| c.disturbances.gusts = int_in(n, v, 0, MAX_GUSTS as i64)?,
        get: |c| Value::Int(c.disturbances.gusts as i64)),
    keyword!("gust_duration", "Sequence[float]", "s", "(low, high) of a gust's duration", physics: false,
        set: |c, n, v| c.disturbances.gust_duration = range(n, v)?,
        get: |c| Value::reals(&[c.disturbances.gust_duration.0, c.disturbances.gust_duration.1])),
    real!("disturbance_horizon", "s", "span over which gust onsets are drawn", disturbances.horizon),
    real!("terminate_distance", "m", "termination distance from the target", terminate_distance),
    keyword!("allow_reverse_cone", "bool", "-", "failed rotors: cone motors may also spin backwards", physics: false,
        set: |c, n, v| c.allow_reverse_cone = boolean(n, v)?, get: |c| Value::Bool(c.allow_reverse_cone)),
    keyword!("substeps", "int", "-", "physics steps (of `dt`) per control step", physics: false,
        set: |c, n, v| c.substeps = int_in(n, v, 1, MAX_SUBSTEPS as i64)?, get: |c| Value::Int(c.substeps as i64)),
    keyword!("observation", r#"Literal["v0", "v1"]"#, "-", "`\"v0\"` (35 entries) or `\"v1\"` (38)", physics: false,
        set: |c, n, v| c.observation = ObservationLayout::parse(text(n, v)?)?,
        get: |c| Value::text(c.observation.name())),
    keyword!("action_history", "int", "-", "past actions appended to the observation, newest first, at most 4",
        physics: false,
        set: |c, n, v| c.action_history = int_in(n, v, 0, i64::MAX)?,
        get: |c| Value::Int(c.action_history as i64)),
    keyword!("observe_loop", "bool", "-",
        "append the episode's observation and actuation delays and its cone and rotor motors' time constants \
        [s] to the observation (a setup that measured them)", physics: false,
        set: |c, n, v| c.observe_loop = boolean(n, v)?, get: |c| Value::Bool(c.observe_loop)),
    // The task and its reference (checked by `Track::validate`; refused with the hover task by
    // `EnvConfig::from_keywords`), and the reward's weights.
    keyword!("task", r#"Literal["hover", "track", "land"]"#, "-",
        "`\"hover\"` (hold `target`), `\"track\"` (follow a reference r(t) drawn per episode) or `\"land\"` \
        (touch down on the pad under `target`)", physics: false,
        set: |c, n, v| c.task = Task::parse(text(n, v)?)?, get: |c| Value::text(c.task.name())),
    keyword!("reference", r#"Literal["mixed", "figure_eight", "smooth", "constant"]"#, "-",
        "`track`: the reference family (`\"mixed\"`: a figure-eight or a smooth path, 1/2 each)", physics: false,
        set: |c, n, v| c.track.family = ReferenceFamily::parse(text(n, v)?)?,
        get: |c| Value::text(c.track.family.name())),
    real!("reference_speed_max", "m/s", "`track`: bound on the reference's speed", track.speed_max),
    real!("reference_accel_max", "m/s²", "`track`: bound on the reference's acceleration", track.accel_max),
    keyword!("reference_half_width", "Sequence[float]", "m", "`track`: (low, high) of a figure-eight's half-width",
        physics: false,
        set: |c, n, v| c.track.half_width = range(n, v)?,
        get: |c| Value::reals(&[c.track.half_width.0, c.track.half_width.1])),
    keyword!("reference_period", "Sequence[float]", "s",
        "`track`: (low, high) of a figure-eight's period, lengthened where the bounds need it", physics: false,
        set: |c, n, v| c.track.period = range(n, v)?,
        get: |c| Value::reals(&[c.track.period.0, c.track.period.1])),
    real!("reference_extent", "m", "`track`: largest excursion of a smooth path along each axis", track.extent),
    keyword!("reference_preview", "Sequence[float]", "s",
        "`track`: instants ahead (at most 4) at which the observation previews r(t + τ) − r(t)", physics: false,
        set: |c, n, v| {
            let v = reals_up_to::<MAX_PREVIEW>(n, v)?;
            c.track.n_preview = v.len();
            c.track.preview = std::array::from_fn(|k| v.get(k).copied().unwrap_or(0.0));
        },
        get: |c| Value::reals(c.track.preview())),
    keyword!("start_height", "Sequence[float]", "m", "`land`: (low, high) of the start's height above the pad",
        physics: false,
        set: |c, n, v| c.land.start_height = range(n, v)?,
        get: |c| Value::reals(&[c.land.start_height.0, c.land.start_height.1])),
    real!("landing_gear", "m", "`land`: height of the feet below the thrust points (the level body's contact height)",
        land.landing_gear),
    keyword!("descent_speed", "Sequence[float]", "m/s",
        "`land`: (approach, touchdown) speeds of the descent reference the reward follows", physics: false,
        set: |c, n, v| c.land.descent_speed = range(n, v)?,
        get: |c| Value::reals(&[c.land.descent_speed.0, c.land.descent_speed.1])),
    real!("ground_effect_radius", "m",
        "`land`: rotor radius R of Cheeseman and Bennett's ground effect 1/(1 − (R/4z)²); 0 = none",
        land.ground_effect_radius),
    real!("touchdown_miss_bonus", "-",
        "`land`: share of the touchdown bonus kept by a touchdown that breaks the landed rule (1: the quality \
        alone; 0: none)", land.miss_bonus),
    real!("reward_position", "1/m", "reward weight of the distance to the goal ‖p − r(t)‖", reward.position),
    real!("reward_velocity", "s/m", "reward weight of the velocity error ‖v − ṙ(t)‖", reward.velocity),
    real!("reward_body_rate", "s/rad", "reward weight of the body rates ‖ω_B‖", reward.body_rate),
    real!("reward_tilt", "-", "reward weight of 1 − cos(tilt), tilt from the attitude reference (level)",
        reward.tilt),
    // The vehicle (Fig. 9) and its simulation; `Params::validate` checks them.
    physics!("arm_length", "m", "arm length L, centre to the thrust point", arm_length),
    physics!("link_length", "m", "link length d between the cone and rotor frames (eq. 27 and 34 only)", link_length),
    physics!("gravity", "m/s²", "gravitational acceleration g", gravity),
    physics!("mass", "kg", "total mass m", mass),
    keyword!("body_inertia", "Sequence[float]", "kg·m²", "principal body inertias I_B about X_B, Y_B, Z_B",
        physics: true,
        set: |c, n, v| c.params.body_inertia = reals::<3>(n, v)?, get: |c| Value::reals(&c.params.body_inertia)),
    physics!("cone_inertia_transverse", "kg·m²", "cone-motor inertia transverse to its spin axis",
        cone_inertia_transverse),
    physics!("cone_inertia_axial", "kg·m²", "cone-motor inertia about its spin axis", cone_inertia_axial),
    physics!("rotor_inertia_transverse", "kg·m²", "rotor inertia transverse to its spin axis",
        rotor_inertia_transverse),
    physics!("rotor_inertia_axial", "kg·m²", "rotor inertia about its spin axis", rotor_inertia_axial),
    physics!("k_f", "N·s²/rad²", "thrust coefficient (eq. 21)", k_f),
    physics!("k_m", "N·m·s²/rad²", "drag-moment coefficient (eq. 22)", k_m),
    physics!("dt", "s", "physics (RK4) step, in (0, 0.1]", dt),
    // The env derives a limit not given from the hover rates (`validated`); the simulator's default is 2000.
    keyword!("cone_rate_max", "float", "rad/s", "cone-motor rate limit θ̇_max, which scales the actions (env: 2·θ̇_c \
        of eq. 32-33 unless given)", physics: true,
        set: |c, n, v| c.cone_rate_max = Some(real(n, v)?), get: |c| option(c.cone_rate_max)),
    keyword!("rotor_rate_max", "float", "rad/s", "rotor-motor rate limit ϖ_max, which scales the actions (env: 2·ϖ_2 \
        of eq. 29 unless given)", physics: true,
        set: |c, n, v| c.rotor_rate_max = Some(real(n, v)?), get: |c| option(c.rotor_rate_max)),
];

/// `failed_rotors`: `"all"`, `"none"`, `"random"` or arm numbers.
fn failed_rotors(name: &str, v: &Value) -> Result<FailedRotors, Error> {
    Ok(match v {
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
    })
}

fn names(physics: bool) -> String {
    KEYWORDS
        .iter()
        .filter(|k| k.physics == physics)
        .map(|k| k.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The declaration of keyword `name` (of the physics parameters only, when `physics_only`), or the
/// unknown-keyword error listing what is allowed (a `TypeError` in Python, in Python's own wording).
pub fn keyword(name: &str, physics_only: bool) -> Result<&'static Keyword, Error> {
    match KEYWORDS.iter().find(|k| k.name == name && (k.physics || !physics_only)) {
        Some(k) => Ok(k),
        None => Err(Error::Unknown {
            name: name.to_string(),
            allowed: if physics_only {
                names(true)
            } else {
                format!("{}, or a physics parameter: {}", names(false), names(true))
            },
        }),
    }
}

/// Sets the keywords of `items` on `cfg` (but `preset`, which the env applies first): `motor_tau` first
/// (it sets both time constants, and the specific ones override it whatever the order), then the others
/// in order. `None` keeps a value.
pub(super) fn set_all<'a>(
    cfg: &mut EnvConfig,
    items: impl IntoIterator<Item = (&'a str, &'a Value)> + Clone,
    physics_only: bool,
) -> Result<(), Error> {
    let first = items.clone().into_iter().filter(|(k, _)| *k == "motor_tau");
    let rest = items
        .into_iter()
        .filter(|(k, _)| *k != "motor_tau" && (physics_only || *k != "preset"));
    for (name, v) in first.chain(rest) {
        // The name is checked whatever the value: an unknown keyword is refused even as None.
        let k = keyword(name, physics_only)?;
        if *v != Value::None {
            (k.set)(cfg, name, v)?;
        }
    }
    Ok(())
}

/// The simulator's parameters: `base` with the physics keywords of `items` applied, validated. Any other
/// keyword is unknown.
pub fn physics_from_keywords<'a>(
    base: Params,
    items: impl IntoIterator<Item = (&'a str, &'a Value)> + Clone,
) -> Result<Params, Error> {
    let mut cfg = EnvConfig {
        params: base,
        cone_rate_max: Some(base.cone_rate_max),
        rotor_rate_max: Some(base.rotor_rate_max),
        ..EnvConfig::default()
    };
    set_all(&mut cfg, items, true)?;
    let p = Params {
        cone_rate_max: cfg.cone_rate_max.unwrap_or(base.cone_rate_max),
        rotor_rate_max: cfg.rotor_rate_max.unwrap_or(base.rotor_rate_max),
        ..cfg.params
    };
    p.validate()?;
    Ok(p)
}

impl EnvConfig {
    /// Sets one keyword argument of [`KEYWORDS`]; `None` keeps the value. An unknown name is
    /// [`Error::Unknown`], a value of the wrong kind [`Error::Type`], a bad value [`Error::Invalid`];
    /// ranges that depend on other fields are checked by [`EnvConfig::validated`].
    pub fn set(&mut self, name: &str, v: &Value) -> Result<(), Error> {
        if *v == Value::None {
            return Ok(());
        }
        (keyword(name, false)?.set)(self, name, v)
    }

    /// The current value of a keyword argument of [`KEYWORDS`] (for the docs and `info`); `None` for an
    /// unknown name.
    pub fn get(&self, name: &str) -> Option<Value> {
        KEYWORDS.iter().find(|k| k.name == name).map(|k| (k.get)(self))
    }
}
