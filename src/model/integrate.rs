//! RK4 integration of the dynamics over a physics step, and the stepping under held motor commands:
//! the general variant (any motors) and the one for ideal motors, whose cone angles move at constant
//! rates.

use nalgebra::Vector3;

use super::dynamics::{ArmRates, External};
use super::geometry::{ConeTrig, Model};
use super::state::{normalize_quaternion, Inputs, State, CONE_ANGLE, CONE_RATE, ROTOR_RATE, STATE_LEN};

impl Model {
    /// Saturates motor commands to the motor ranges: θ̇ ∈ [−θ̇_max, θ̇_max], ϖ ∈ [0, ϖ_max] (eq. 2).
    #[inline]
    pub fn saturate(&self, u: &Inputs) -> Inputs {
        let p = &self.params;
        let mut out = *u;
        for k in 0..4 {
            out[k] = u[k].clamp(-p.cone_rate_max, p.cone_rate_max);
            out[4 + k] = u[4 + k].clamp(0.0, p.rotor_rate_max);
        }
        out
    }

    /// Prepares a step: saturates the commands and, for ideal motors, sets the applied rates to them.
    #[inline]
    pub fn apply_commands(&self, y: &mut State, u: &Inputs) -> Inputs {
        let u = self.saturate(u);
        if self.params.cone_motor_tau == 0.0 {
            y[CONE_RATE..CONE_RATE + 4].copy_from_slice(&u[..4]);
        }
        if self.params.rotor_motor_tau == 0.0 {
            y[ROTOR_RATE..ROTOR_RATE + 4].copy_from_slice(&u[4..]);
        }
        u
    }

    /// One RK4 step of length `dt` under constant (saturated) commands, then quaternion renormalisation.
    #[inline]
    pub fn rk4_step(&self, y: &mut State, u: &Inputs) {
        self.rk4_step_from(y, u, self.rotor_axes(y), &External::NONE);
    }

    /// [`Model::rk4_step`] given the rotor axes at `y`; returns the rotor axes at the new state.
    #[inline]
    fn rk4_step_from(&self, y: &mut State, u: &Inputs, axes1: [Vector3<f64>; 4], ext: &External) -> [Vector3<f64>; 4] {
        let h = self.params.dt;
        let k1 = self.derivative_with_axes(y, u, &axes1, &self.arm_rates(y), ext);
        let start = angles(y);
        let y2 = axpy(y, 0.5 * h, &k1);
        // An arm whose cone angle did not move between stages keeps its rotor axis (a cone motor at
        // rest, or stages 2 and 3 under a constant cone rate): only the others are evaluated again.
        let axes2 = self.axes_moved(&start, &axes1, &y2);
        let k2 = self.derivative_with_axes(&y2, u, &axes2, &self.arm_rates(&y2), ext);
        let y3 = axpy(y, 0.5 * h, &k2);
        let axes3 = self.axes_moved(&angles(&y2), &axes2, &y3);
        let k3 = self.derivative_with_axes(&y3, u, &axes3, &self.arm_rates(&y3), ext);
        let y4 = axpy(y, h, &k3);
        let axes4 = self.axes_moved(&angles(&y3), &axes3, &y4);
        let k4 = self.derivative_with_axes(&y4, u, &axes4, &self.arm_rates(&y4), ext);
        for i in 0..STATE_LEN {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        normalize_quaternion(y);
        // With equal slopes in all four stages (constant cone rates), RK4's exact angle update is
        // θ + h·θ̇, which is stage 4's angle: take it, so stage 4's axes serve the next step's stage 1.
        let a = CONE_ANGLE..CONE_ANGLE + 4;
        if k1[a.clone()] == k2[a.clone()] && k2[a.clone()] == k3[a.clone()] && k3[a.clone()] == k4[a.clone()] {
            y[a.clone()].copy_from_slice(&y4[a]);
            axes4
        } else {
            self.axes_moved(&start, &axes1, y)
        }
    }

    /// The rotor axes at `to`'s cone angles, given `axes` at the angles `from`: an arm whose angle is
    /// unchanged keeps its axis (the same value a fresh evaluation gives), the others are evaluated.
    #[inline]
    fn axes_moved(&self, from: &[f64; 4], axes: &[Vector3<f64>; 4], to: &State) -> [Vector3<f64>; 4] {
        std::array::from_fn(|k| {
            let theta = to[CONE_ANGLE + k];
            if theta == from[k] {
                axes[k]
            } else {
                self.rotor_axis(k, theta)
            }
        })
    }

    /// RK4 step for ideal motors, whose rates are constant over the step (`rates`): the cone angles
    /// move linearly, so the axes at the half and full step come from `trig` advanced by the
    /// angle-addition formulas, and stages 2 and 3 share theirs. Returns the rotor axes at the new
    /// state.
    #[inline]
    fn rk4_step_constant_cones(
        &self,
        y: &mut State,
        u: &Inputs,
        axes1: &[Vector3<f64>; 4],
        rates: &ArmRates,
        trig: &mut ConeTrig,
        ext: &External,
    ) -> [Vector3<f64>; 4] {
        let h = self.params.dt;
        // The derivative reads the cone angles only through the axes, and the motor rates are
        // constant, so the stages need only position, velocity, attitude and body rates.
        let k1 = self.derivative_with_axes(y, u, axes1, rates, ext);
        let y2 = axpy_moving(y, 0.5 * h, &k1);
        trig.advance();
        let axes2 = self.rotor_axes_trig(trig);
        let k2 = self.derivative_with_axes(&y2, u, &axes2, rates, ext);
        let y3 = axpy_moving(y, 0.5 * h, &k2);
        let k3 = self.derivative_with_axes(&y3, u, &axes2, rates, ext);
        let y4 = axpy_moving(y, h, &k3);
        trig.advance();
        let axes4 = self.rotor_axes_trig(trig);
        let k4 = self.derivative_with_axes(&y4, u, &axes4, rates, ext);
        for i in 0..CONE_ANGLE {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        normalize_quaternion(y);
        // All four stages have the slope θ̇, so RK4's angle update is exactly θ + h·θ̇.
        for k in 0..4 {
            y[CONE_ANGLE + k] += h * y[CONE_RATE + k];
        }
        axes4
    }

    /// Advances `n` physics steps holding the motor commands `u` [rad/s] (saturated to the motor ranges).
    #[inline]
    pub fn step(&self, y: &mut State, u: &Inputs, n: usize) {
        self.step_external(y, u, n, &External::NONE);
    }

    /// [`Model::step`] with an external force and moment acting, constant over the `n` steps.
    #[inline]
    pub fn step_external(&self, y: &mut State, u: &Inputs, n: usize, ext: &External) {
        self.step_watched(y, u, n, ext, |_| false);
    }

    /// [`Model::step_external`], with `stop` called on the state after every physics step: the run ends
    /// after the first step for which it returns true. Returns the number of steps run. The steps are those
    /// of `step_external` (the same operations in the same order).
    #[inline]
    pub fn step_watched(
        &self,
        y: &mut State,
        u: &Inputs,
        n: usize,
        ext: &External,
        mut stop: impl FnMut(&State) -> bool,
    ) -> usize {
        let u = self.apply_commands(y, u);
        if self.params.cone_motor_tau == 0.0 && self.params.rotor_motor_tau == 0.0 {
            let half = 0.5 * self.params.dt;
            let rates = self.arm_rates(y);
            let mut done = 0;
            while done < n {
                // Restart the angle-addition walk from the state's angles every TRIG_RESYNC steps, so
                // its rounding (about one ulp per half step) never accumulates beyond ~1e-14.
                let mut trig = ConeTrig::new(y, half);
                let mut axes = self.rotor_axes_trig(&trig);
                for _ in 0..TRIG_RESYNC.min(n - done) {
                    axes = self.rk4_step_constant_cones(y, &u, &axes, &rates, &mut trig, ext);
                    done += 1;
                    if stop(y) {
                        return done;
                    }
                }
            }
        } else {
            let mut axes = self.rotor_axes(y);
            for done in 1..=n {
                axes = self.rk4_step_from(y, &u, axes, ext);
                if stop(y) {
                    return done;
                }
            }
        }
        n
    }
}

/// The four cone angles of a state.
#[inline]
fn angles(y: &State) -> [f64; 4] {
    std::array::from_fn(|k| y[CONE_ANGLE + k])
}

/// Physics steps between fresh evaluations of sin and cos of the cone angles (constant cone rates).
const TRIG_RESYNC: usize = 16;

/// y + a·k over the first `n` entries of the state; the rest is copied from `y`.
#[inline]
fn axpy_first(y: &State, a: f64, k: &State, n: usize) -> State {
    let mut out = *y;
    for i in 0..n {
        out[i] += a * k[i];
    }
    out
}

/// y + a·k.
#[inline]
fn axpy(y: &State, a: f64, k: &State) -> State {
    axpy_first(y, a, k, STATE_LEN)
}

/// y + a·k over position, velocity, attitude and body rates (the entries before the cone angles).
#[inline]
fn axpy_moving(y: &State, a: f64, k: &State) -> State {
    axpy_first(y, a, k, CONE_ANGLE)
}
