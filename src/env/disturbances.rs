//! Disturbances: a steady wind and random gusts, drawn per episode, handed to the model as an external
//! force (world frame) and moment (body frame), constant over each control step.

use std::f64::consts::PI;

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha12Rng;

use crate::model::External;
use crate::params::{check_range, Error};

/// Most gusts per episode.
pub const MAX_GUSTS: usize = 4;

/// The disturbance model (default: none; v1: two gusts of up to 0.5·m·g).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbances {
    /// Largest steady wind force, as a fraction of m·g: magnitude uniform in [0, wind_max]·m·g,
    /// horizontal, direction uniform, for the whole episode (default: 0).
    pub wind_max: f64,
    /// Largest gust force, as a fraction of m·g: each gust's peak is uniform in [0, gust_max]·m·g, its
    /// direction uniform on the sphere (default: 0).
    pub gust_max: f64,
    /// Largest gust moment [N·m], peak uniform in [0, gust_moment_max], direction uniform, in F_B
    /// (default: 0).
    pub gust_moment_max: f64,
    /// Gusts per episode, at most [`MAX_GUSTS`] (default: 2).
    pub gusts: usize,
    /// Range of a gust's duration [s] (default: 0.2-1.0 s).
    pub gust_duration: (f64, f64),
    /// Span [s] over which gust onsets are drawn, uniformly (default: 10 s, the episode).
    pub horizon: f64,
}

impl Default for Disturbances {
    fn default() -> Self {
        Disturbances {
            wind_max: 0.0,
            gust_max: 0.0,
            gust_moment_max: 0.0,
            gusts: 2,
            gust_duration: (0.2, 1.0),
            horizon: 10.0,
        }
    }
}

impl Disturbances {
    pub fn is_active(&self) -> bool {
        self.wind_max > 0.0 || ((self.gust_max > 0.0 || self.gust_moment_max > 0.0) && self.gusts > 0)
    }

    pub fn validate(&self) -> Result<(), Error> {
        for (name, v) in [
            ("wind_max", self.wind_max),
            ("gust_max", self.gust_max),
            ("gust_moment_max", self.gust_moment_max),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(name, v, "must be finite and >= 0"));
            }
        }
        if self.gusts > MAX_GUSTS {
            return Err(Error::invalid("gusts", self.gusts, format!("must be <= {MAX_GUSTS}")));
        }
        check_range("gust_duration", self.gust_duration, true)?;
        if !(self.horizon.is_finite() && self.horizon > 0.0) {
            return Err(Error::invalid(
                "disturbance_horizon",
                self.horizon,
                "must be finite and > 0",
            ));
        }
        Ok(())
    }

    /// The episode's wind and gusts for a vehicle of weight `weight` = m·g [N].
    pub fn draw(&self, weight: f64, rng: &mut ChaCha12Rng) -> Weather {
        let mut w = Weather::default();
        if !self.is_active() {
            return w;
        }
        if self.wind_max > 0.0 {
            let f = rng.random_range(0.0..=self.wind_max) * weight;
            let a = rng.random_range(0.0..2.0 * PI);
            w.wind = Vector3::new(f * a.cos(), f * a.sin(), 0.0);
        }
        if self.gust_max > 0.0 || self.gust_moment_max > 0.0 {
            for g in w.gusts.iter_mut().take(self.gusts) {
                let onset = rng.random_range(0.0..self.horizon);
                let duration = rng.random_range(self.gust_duration.0..=self.gust_duration.1);
                let force = unit(rng) * (rng.random_range(0.0..=self.gust_max) * weight);
                let moment = unit(rng) * rng.random_range(0.0..=self.gust_moment_max);
                *g = Gust {
                    onset,
                    duration,
                    force,
                    moment,
                };
            }
        }
        w
    }
}

/// A direction uniform on the unit sphere.
fn unit(rng: &mut ChaCha12Rng) -> Vector3<f64> {
    let z: f64 = rng.random_range(-1.0..=1.0);
    let a = rng.random_range(0.0..2.0 * PI);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(r * a.cos(), r * a.sin(), z)
}

/// One gust: a 1 − cos pulse of the peak force and moment from `onset` for `duration` [s].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Gust {
    pub onset: f64,
    pub duration: f64,
    /// Peak force, world frame [N].
    pub force: Vector3<f64>,
    /// Peak moment, body frame [N·m].
    pub moment: Vector3<f64>,
}

/// One episode's disturbances.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Weather {
    /// Steady wind force, world frame [N].
    pub wind: Vector3<f64>,
    /// Gusts (unused ones have zero duration).
    pub gusts: [Gust; MAX_GUSTS],
}

impl Weather {
    /// The external force and moment at time `t` [s]: the wind plus every gust's
    /// ½(1 − cos(2π(t − onset)/duration)) share of its peak inside its window, nothing outside.
    pub fn at(&self, t: f64) -> External {
        let mut e = External {
            force: self.wind,
            moment: Vector3::zeros(),
        };
        for g in &self.gusts {
            if g.duration > 0.0 && t >= g.onset && t < g.onset + g.duration {
                let s = 0.5 * (1.0 - (2.0 * PI * (t - g.onset) / g.duration).cos());
                e.force += g.force * s;
                e.moment += g.moment * s;
            }
        }
        e
    }
}
