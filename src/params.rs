//! Vehicle and simulation parameters (Fig. 9 of the paper) and their validation.

use std::f64::consts::FRAC_PI_4;
use std::fmt;

/// An invalid argument or parameter: names the field, the value and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// `field` has `value`, outside `allowed` (a `ValueError` in Python).
    Invalid {
        field: String,
        value: String,
        allowed: String,
    },
    /// `field` has a value of the wrong kind (a `TypeError` in Python).
    Type {
        field: String,
        value: String,
        expected: String,
    },
    /// An unknown keyword argument (a `TypeError` in Python, as for any function).
    Unknown { name: String, allowed: String },
    /// The memory for `field` = `value` could not be allocated (a `MemoryError` in Python).
    Memory { field: String, value: String, bytes: usize },
}

impl Error {
    pub fn invalid(field: impl Into<String>, value: impl Shown, allowed: impl Into<String>) -> Self {
        Error::Invalid {
            field: field.into(),
            value: value.shown(),
            allowed: allowed.into(),
        }
    }

    /// The allocation for `field` = `value` failed (a `MemoryError` in Python).
    pub fn memory(field: impl Into<String>, value: impl fmt::Display, bytes: usize) -> Self {
        Error::Memory {
            field: field.into(),
            value: value.to_string(),
            bytes,
        }
    }
}

impl Error {
    /// The argument or field the error names.
    pub fn field(&self) -> &str {
        match self {
            Error::Invalid { field, .. } | Error::Type { field, .. } | Error::Memory { field, .. } => field,
            Error::Unknown { name, .. } => name,
        }
    }
}

/// A float as Python's `repr` shows it: the shortest digits that round-trip, with an exponent outside
/// [1e-4, 1e16) (so that 1e300 is not printed as 301 digits).
pub fn num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Checks a (low, high) range: finite, `0 <= low <= high` (`0 < low` when `positive`).
pub fn check_range(name: &str, (lo, hi): (f64, f64), positive: bool) -> Result<(), Error> {
    let low_ok = if positive { 0.0 < lo } else { 0.0 <= lo };
    if !(lo.is_finite() && hi.is_finite() && low_ok && lo <= hi) {
        let rule = if positive { "0 < low" } else { "0 <= low" };
        return Err(Error::invalid(
            name,
            format!("({}, {})", num(lo), num(hi)),
            format!("must be (low, high) with {rule} <= high, finite"),
        ));
    }
    Ok(())
}

/// A value as an error message shows it: floats in the short form of [`num`], the rest as displayed.
pub trait Shown {
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        num(*self)
    }
}

impl Shown for str {
    fn shown(&self) -> String {
        self.to_string()
    }
}

impl Shown for String {
    fn shown(&self) -> String {
        self.clone()
    }
}

macro_rules! shown_as_displayed {
    ($($t:ty),*) => {$(
        impl Shown for $t {
            fn shown(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
shown_as_displayed!(usize, u32, u64, i64);

impl<T: Shown + ?Sized> Shown for &T {
    fn shown(&self) -> String {
        (**self).shown()
    }
}

impl Error {
    pub fn type_error(field: impl Into<String>, value: impl Shown, expected: &str) -> Self {
        Error::Type {
            field: field.into(),
            value: value.shown(),
            expected: expected.to_string(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Invalid { field, value, allowed } => {
                write!(f, "{field} = {value} is invalid: {allowed}")
            }
            Error::Type { field, value, expected } => write!(f, "{field} must be {expected}, got {value}"),
            // Python's own wording for an unknown keyword, which clients match (TorchRL drops `frameskip` on it).
            Error::Unknown { name, allowed } => {
                write!(f, "got an unexpected keyword argument '{name}'; allowed: {allowed}")
            }
            Error::Memory { field, value, bytes } => write!(
                f,
                "{field} = {value} needs {:.1} GB of memory, which could not be allocated",
                *bytes as f64 / 1e9
            ),
        }
    }
}

impl std::error::Error for Error {}

/// Parameters of one quad-cone-rotor and of its simulation.
///
/// Defaults are the values of Fig. 9, the cone angle φ = π/10 used in Figs. 11-13, a 1 ms physics
/// step and ideal motors (the paper's assumption).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Cone angle φ [rad], in [0, π/4) (default: π/10).
    pub phi: f64,
    /// Arm length L, centre to the thrust point [m] (default: 0.1785, Fig. 9).
    pub arm_length: f64,
    /// Link length d between cone-frame and rotor-frame origins [m] (default: 0.01, Fig. 9).
    /// Enters only eq. 27 and eq. 34; ignored in the dynamics, as in the paper.
    pub link_length: f64,
    /// Gravitational acceleration g [m/s²] (default: 9.8, Fig. 9).
    pub gravity: f64,
    /// Total mass m [kg] (default: 0.429, Fig. 9).
    pub mass: f64,
    /// Body inertia I_B, principal moments about X_B, Y_B, Z_B [kg·m²]
    /// (default: diag(2.238e-3, 2.985e-3, 4.804e-3), Fig. 9).
    pub body_inertia: [f64; 3],
    /// Cone-motor inertia I_C about an axis transverse to its spin axis [kg·m²] (default: 1e-10, Fig. 9).
    pub cone_inertia_transverse: f64,
    /// Cone-motor inertia I_C about its spin axis Z_Ci [kg·m²] (default: 2.030e-5, Fig. 9).
    pub cone_inertia_axial: f64,
    /// Rotor (propeller) inertia I_R about an axis transverse to its spin axis [kg·m²] (default: 1e-10, Fig. 9).
    pub rotor_inertia_transverse: f64,
    /// Rotor (propeller) inertia I_R about its spin axis Z_Ri [kg·m²] (default: 2.030e-5, Fig. 9).
    pub rotor_inertia_axial: f64,
    /// Thrust coefficient k_f [N·s²/rad²] (default: 8.048e-6, Fig. 9), eq. 21.
    pub k_f: f64,
    /// Drag-moment coefficient k_m [N·m·s²/rad²] (default: 2.423e-7, Fig. 9), eq. 22.
    pub k_m: f64,
    /// Physics (RK4) step [s] (default: 1e-3).
    pub dt: f64,
    /// First-order time constant of the cone motors [s]; 0 = ideal motors (default: 0).
    pub cone_motor_tau: f64,
    /// First-order time constant of the rotor motors [s]; 0 = ideal motors (default: 0).
    pub rotor_motor_tau: f64,
    /// Cone-motor rate limit [rad/s]: commands are saturated to [−limit, limit] (default: 2000).
    pub cone_rate_max: f64,
    /// Rotor-motor rate limit [rad/s]: commands are saturated to [0, limit], eq. 2 (default: 2000).
    pub rotor_rate_max: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            phi: std::f64::consts::PI / 10.0,
            arm_length: 0.1785,
            link_length: 0.01,
            gravity: 9.8,
            mass: 0.429,
            body_inertia: [2.238e-3, 2.985e-3, 4.804e-3],
            cone_inertia_transverse: 1e-10,
            cone_inertia_axial: 2.030e-5,
            rotor_inertia_transverse: 1e-10,
            rotor_inertia_axial: 2.030e-5,
            k_f: 8.048e-6,
            k_m: 2.423e-7,
            dt: 1e-3,
            cone_motor_tau: 0.0,
            rotor_motor_tau: 0.0,
            cone_rate_max: 2000.0,
            rotor_rate_max: 2000.0,
        }
    }
}

/// The names of the scalar parameters, in the order of [`Params::scalar_fields`].
pub const SCALAR_FIELDS: [&str; 16] = [
    "phi",
    "arm_length",
    "link_length",
    "gravity",
    "mass",
    "cone_inertia_transverse",
    "cone_inertia_axial",
    "rotor_inertia_transverse",
    "rotor_inertia_axial",
    "k_f",
    "k_m",
    "dt",
    "cone_motor_tau",
    "rotor_motor_tau",
    "cone_rate_max",
    "rotor_rate_max",
];

impl Params {
    /// Mutable access to a scalar field by name (for keyword overrides).
    pub fn scalar_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "phi" => &mut self.phi,
            "arm_length" => &mut self.arm_length,
            "link_length" => &mut self.link_length,
            "gravity" => &mut self.gravity,
            "mass" => &mut self.mass,
            "cone_inertia_transverse" => &mut self.cone_inertia_transverse,
            "cone_inertia_axial" => &mut self.cone_inertia_axial,
            "rotor_inertia_transverse" => &mut self.rotor_inertia_transverse,
            "rotor_inertia_axial" => &mut self.rotor_inertia_axial,
            "k_f" => &mut self.k_f,
            "k_m" => &mut self.k_m,
            "dt" => &mut self.dt,
            "cone_motor_tau" => &mut self.cone_motor_tau,
            "rotor_motor_tau" => &mut self.rotor_motor_tau,
            "cone_rate_max" => &mut self.cone_rate_max,
            "rotor_rate_max" => &mut self.rotor_rate_max,
            _ => return None,
        })
    }

    /// Checks every field; the error names the first offending one and its allowed range.
    pub fn validate(&self) -> Result<(), Error> {
        let mut p = *self;
        for name in SCALAR_FIELDS {
            let v = *p.scalar_mut(name).expect("listed field");
            if !v.is_finite() {
                return Err(Error::invalid(name, v, "must be finite"));
            }
        }
        for (i, v) in self.body_inertia.iter().enumerate() {
            if !v.is_finite() || *v <= 0.0 {
                return Err(Error::invalid(
                    format!("body_inertia[{i}]"),
                    v,
                    "must be finite and > 0",
                ));
            }
        }
        if !(0.0..FRAC_PI_4).contains(&self.phi) {
            return Err(Error::invalid("phi", self.phi, "must lie in [0, pi/4)"));
        }
        let positive = [
            ("arm_length", self.arm_length),
            ("mass", self.mass),
            ("gravity", self.gravity),
            ("dt", self.dt),
            ("cone_rate_max", self.cone_rate_max),
            ("rotor_rate_max", self.rotor_rate_max),
        ];
        for (name, v) in positive {
            if v <= 0.0 {
                return Err(Error::invalid(name, v, "must be > 0"));
            }
        }
        let non_negative = [
            ("link_length", self.link_length),
            ("cone_inertia_transverse", self.cone_inertia_transverse),
            ("cone_inertia_axial", self.cone_inertia_axial),
            ("rotor_inertia_transverse", self.rotor_inertia_transverse),
            ("rotor_inertia_axial", self.rotor_inertia_axial),
            ("k_f", self.k_f),
            ("k_m", self.k_m),
            ("cone_motor_tau", self.cone_motor_tau),
            ("rotor_motor_tau", self.rotor_motor_tau),
        ];
        for (name, v) in non_negative {
            if v < 0.0 {
                return Err(Error::invalid(name, v, "must be >= 0"));
            }
        }
        if self.dt > 0.1 {
            return Err(Error::invalid("dt", self.dt, "must be in (0, 0.1] s"));
        }
        Ok(())
    }

    /// Whether the motors follow a first-order lag (either time constant positive).
    pub fn has_motor_lag(&self) -> bool {
        self.cone_motor_tau > 0.0 || self.rotor_motor_tau > 0.0
    }
}
