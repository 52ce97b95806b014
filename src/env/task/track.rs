//! The tracking task's reference family (EVALUATION.md, "Tracking a moving reference"): per episode, a
//! figure-eight or a smooth random path through the target, drawn from the environment's own generator,
//! with its speed and acceleration bounded by construction.
//!
//! - **Figure-eight**: r(t) = c + A·sin(ωt)·e₁ + (A/2)·sin(2ωt)·e₂, a lemniscate of Gerono of half-width A
//!   in the plane (e₁, e₂) of a uniformly random orientation. Its peak speed is √2·A·ω (at the centre) and
//!   its peak acceleration (17/8)·A·ω² (where sin²(ωt) = 17/32). A and the period 2π/ω are drawn from their
//!   ranges; the period is lengthened where that is needed to keep both peaks within their bounds.
//! - **Smooth random path**: each axis k is a sum of [`HARMONICS`] sinusoids,
//!   r_k(t) = c_k + Σ_j a_jk·(sin(ω_jk·t + φ_jk) − sin φ_jk), with frequencies drawn in
//!   [2π/20, 2π/4] rad/s and phases in [0, 2π). The amplitudes are scaled by one factor so that the
//!   bounds Σ_j |a_jk|·ω_jk (speed), Σ_j |a_jk|·ω_jk² (acceleration) over the three axes, and the reach
//!   2·Σ_j |a_jk| per axis meet `speed_max`, `accel_max` and `extent` (the tightest of the three binds).
//!
//! Both start at the target c, r(0) = c (to rounding), where the vehicle's start is drawn. A constant reference
//! (`constant`) is the hover task's goal.

use std::f64::consts::TAU;

use rand::Rng;

use crate::params::{check_range, num, Error};

use super::land::Descent;
use super::Goal;

/// Most preview instants of the observation.
pub const MAX_PREVIEW: usize = 4;
/// Sinusoids per axis of a smooth random path.
pub const HARMONICS: usize = 2;
/// Frequency range of a smooth path's sinusoids [rad/s]: periods of 4-20 s.
pub const SMOOTH_OMEGA: (f64, f64) = (TAU / 20.0, TAU / 4.0);
/// Peak acceleration of a figure-eight of half-width A and rate ω, over A·ω².
const FIGURE_EIGHT_ACCEL: f64 = 17.0 / 8.0;

/// Which references an episode draws from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceFamily {
    /// r(t) = the target: the hover task, measured as a tracking task.
    Constant,
    FigureEight,
    Smooth,
    /// A figure-eight or a smooth path, with probability 1/2 each (default).
    Mixed,
}

impl ReferenceFamily {
    pub fn parse(name: &str) -> Result<Self, Error> {
        match name {
            "constant" => Ok(ReferenceFamily::Constant),
            "figure_eight" => Ok(ReferenceFamily::FigureEight),
            "smooth" => Ok(ReferenceFamily::Smooth),
            "mixed" => Ok(ReferenceFamily::Mixed),
            _ => Err(Error::invalid(
                "reference",
                format!("{name:?}"),
                "must be 'mixed', 'figure_eight', 'smooth' or 'constant'",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ReferenceFamily::Constant => "constant",
            ReferenceFamily::FigureEight => "figure_eight",
            ReferenceFamily::Smooth => "smooth",
            ReferenceFamily::Mixed => "mixed",
        }
    }
}

/// The tracking task's settings (its keywords).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    pub family: ReferenceFamily,
    /// Bound on the reference's speed [m/s] (default 0.5).
    pub speed_max: f64,
    /// Bound on the reference's acceleration [m/s²] (default 0.5).
    pub accel_max: f64,
    /// Range of a figure-eight's half-width [m] (default 0.5-1).
    pub half_width: (f64, f64),
    /// Range of a figure-eight's period [s] (default 8-12), lengthened where the bounds need it.
    pub period: (f64, f64),
    /// Largest excursion of a smooth path from the target along each axis [m] (default 1).
    pub extent: f64,
    /// The instants ahead [s] at which the observation previews the reference, r(t + τ) − r(t); the first
    /// `n_preview` entries are used (default: 0.5 s and 1 s).
    pub preview: [f64; MAX_PREVIEW],
    pub n_preview: usize,
}

impl Default for Track {
    fn default() -> Self {
        Track {
            family: ReferenceFamily::Mixed,
            speed_max: 0.5,
            accel_max: 0.5,
            half_width: (0.5, 1.0),
            period: (8.0, 12.0),
            extent: 1.0,
            preview: [0.5, 1.0, 0.0, 0.0],
            n_preview: 2,
        }
    }
}

impl Track {
    /// The preview instants in use.
    pub fn preview(&self) -> &[f64] {
        &self.preview[..self.n_preview]
    }

    pub fn validate(&self) -> Result<(), Error> {
        for (name, v) in [
            ("reference_speed_max", self.speed_max),
            ("reference_accel_max", self.accel_max),
            ("reference_extent", self.extent),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(name, v, "must be finite and > 0"));
            }
        }
        check_range("reference_half_width", self.half_width, true)?;
        check_range("reference_period", self.period, true)?;
        if let Some(t) = self
            .preview()
            .iter()
            .find(|t| !(t.is_finite() && **t > 0.0 && **t <= 10.0))
        {
            return Err(Error::invalid(
                "reference_preview",
                format!(
                    "({})",
                    self.preview().iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ")
                ),
                format!("each instant must be in (0, 10] s; {} is not", num(*t)),
            ));
        }
        Ok(())
    }

    /// One episode's reference through `centre`. Draws nothing for the constant family.
    pub fn draw(&self, centre: [f64; 3], rng: &mut impl Rng) -> Reference {
        let family = match self.family {
            ReferenceFamily::Mixed if rng.random::<f64>() < 0.5 => ReferenceFamily::FigureEight,
            ReferenceFamily::Mixed => ReferenceFamily::Smooth,
            f => f,
        };
        match family {
            ReferenceFamily::Constant | ReferenceFamily::Mixed => Reference::Fixed { centre },
            ReferenceFamily::FigureEight => {
                let a = rng.random_range(self.half_width.0..=self.half_width.1);
                let period = rng.random_range(self.period.0..=self.period.1);
                let omega = (TAU / period)
                    .min(self.speed_max / (2f64.sqrt() * a))
                    .min((self.accel_max / (FIGURE_EIGHT_ACCEL * a)).sqrt());
                let [e1, e2] = random_plane(rng);
                Reference::FigureEight {
                    centre,
                    half_width: a,
                    omega,
                    e1,
                    e2,
                }
            }
            ReferenceFamily::Smooth => {
                let mut amplitude = [[0.0f64; 3]; HARMONICS];
                let mut omega = [[0.0f64; 3]; HARMONICS];
                let mut phase = [[0.0; 3]; HARMONICS];
                for j in 0..HARMONICS {
                    for k in 0..3 {
                        amplitude[j][k] = rng.random_range(-1.0..=1.0);
                        omega[j][k] = rng.random_range(SMOOTH_OMEGA.0..=SMOOTH_OMEGA.1);
                        phase[j][k] = rng.random_range(0.0..TAU);
                    }
                }
                let axis_sum = |f: &dyn Fn(usize, usize) -> f64| -> [f64; 3] {
                    std::array::from_fn(|k| (0..HARMONICS).map(|j| f(j, k)).sum())
                };
                let norm = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
                let speed = norm(axis_sum(&|j, k| amplitude[j][k].abs() * omega[j][k]));
                let accel = norm(axis_sum(&|j, k| amplitude[j][k].abs() * omega[j][k] * omega[j][k]));
                let reach = axis_sum(&|j, k| 2.0 * amplitude[j][k].abs())
                    .into_iter()
                    .fold(0.0, f64::max);
                let scale = (self.speed_max / speed)
                    .min(self.accel_max / accel)
                    .min(self.extent / reach);
                for row in amplitude.iter_mut() {
                    for a in row.iter_mut() {
                        *a *= scale;
                    }
                }
                Reference::smooth(centre, amplitude, omega, phase)
            }
        }
    }
}

/// Two orthonormal vectors spanning a plane of uniformly random orientation: the first two columns of a
/// uniformly random rotation (Shoemake's quaternion from three uniforms).
fn random_plane(rng: &mut impl Rng) -> [[f64; 3]; 2] {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random_range(0.0..TAU), rng.random_range(0.0..TAU));
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let (w, x, y, z) = (a * u2.sin(), a * u2.cos(), b * u3.sin(), b * u3.cos());
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ],
        [
            2.0 * (x * y - w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + w * x),
        ],
    ]
}

/// One episode's reference r(t), t in seconds from the episode's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// r(t) = centre.
    Fixed { centre: [f64; 3] },
    FigureEight {
        centre: [f64; 3],
        half_width: f64,
        omega: f64,
        e1: [f64; 3],
        e2: [f64; 3],
    },
    Smooth {
        centre: [f64; 3],
        /// Indexed [harmonic][axis].
        amplitude: [[f64; 3]; HARMONICS],
        omega: [[f64; 3]; HARMONICS],
        phase: [[f64; 3]; HARMONICS],
        /// centre − Σ_j a_jk·sin φ_jk, derived once (`Reference::smooth`), so that r(t) is origin +
        /// Σ_j a_jk·sin(ω_jk·t + φ_jk).
        origin: [f64; 3],
    },
    /// The landing task's descent reference.
    Descent(Descent),
}

impl Default for Reference {
    fn default() -> Self {
        Reference::Fixed { centre: [0.0; 3] }
    }
}

impl Reference {
    /// A smooth path through `centre` (indexed [harmonic][axis]).
    pub fn smooth(
        centre: [f64; 3],
        amplitude: [[f64; 3]; HARMONICS],
        omega: [[f64; 3]; HARMONICS],
        phase: [[f64; 3]; HARMONICS],
    ) -> Reference {
        let origin = std::array::from_fn(|k| {
            centre[k] - (0..HARMONICS).map(|j| amplitude[j][k] * phase[j][k].sin()).sum::<f64>()
        });
        Reference::Smooth {
            centre,
            amplitude,
            omega,
            phase,
            origin,
        }
    }

    /// r(t) and ṙ(t).
    #[inline]
    pub fn at(&self, t: f64) -> Goal {
        match self {
            Reference::Fixed { centre } => Goal::fixed(*centre),
            Reference::FigureEight {
                centre,
                half_width: a,
                omega,
                e1,
                e2,
            } => {
                let (s1, c1) = (omega * t).sin_cos();
                let (s2, c2) = (2.0 * s1 * c1, c1 * c1 - s1 * s1);
                let (p1, p2) = (a * s1, 0.5 * a * s2);
                let (v1, v2) = (a * omega * c1, a * omega * c2);
                Goal {
                    position: std::array::from_fn(|k| centre[k] + p1 * e1[k] + p2 * e2[k]),
                    velocity: std::array::from_fn(|k| v1 * e1[k] + v2 * e2[k]),
                }
            }
            Reference::Smooth {
                amplitude,
                omega,
                phase,
                origin,
                ..
            } => {
                let mut g = Goal::fixed(*origin);
                for j in 0..HARMONICS {
                    for k in 0..3 {
                        let (s, c) = (omega[j][k] * t + phase[j][k]).sin_cos();
                        g.position[k] += amplitude[j][k] * s;
                        g.velocity[k] += amplitude[j][k] * omega[j][k] * c;
                    }
                }
                g
            }
            Reference::Descent(d) => d.at(t),
        }
    }

    /// The reference as numbers, for snapshots: a tag, then its fields.
    pub fn to_values(&self) -> Vec<f64> {
        match self {
            Reference::Fixed { centre } => [&[0.0][..], centre].concat(),
            Reference::FigureEight {
                centre,
                half_width,
                omega,
                e1,
                e2,
            } => [&[1.0][..], centre, &[*half_width, *omega], e1, e2].concat(),
            Reference::Smooth {
                centre,
                amplitude,
                omega,
                phase,
                ..
            } => {
                let mut v = [&[2.0][..], centre].concat();
                for block in [amplitude, omega, phase] {
                    v.extend(block.iter().flatten());
                }
                v
            }
            Reference::Descent(d) => [&[3.0][..], &d.to_values()].concat(),
        }
    }

    /// The inverse of [`Reference::to_values`].
    pub fn from_values(v: &[f64]) -> Result<Reference, Error> {
        let bad = || {
            Error::invalid(
                "snapshot",
                format!("{} values for the reference", v.len()),
                "need a reference's tag and fields",
            )
        };
        let three = |at: usize| -> [f64; 3] { [v[at], v[at + 1], v[at + 2]] };
        let h = 3 * HARMONICS;
        match (v.first().map(|t| *t as i64), v.len()) {
            (Some(0), 4) => Ok(Reference::Fixed { centre: three(1) }),
            (Some(1), 12) => Ok(Reference::FigureEight {
                centre: three(1),
                half_width: v[4],
                omega: v[5],
                e1: three(6),
                e2: three(9),
            }),
            (Some(2), n) if n == 4 + 3 * h => {
                let block = |b: usize| -> [[f64; 3]; HARMONICS] { std::array::from_fn(|j| three(4 + b * h + 3 * j)) };
                Ok(Reference::smooth(three(1), block(0), block(1), block(2)))
            }
            (Some(3), 8) => Ok(Reference::Descent(Descent::from_values(&v[1..]))),
            _ => Err(bad()),
        }
    }
}
