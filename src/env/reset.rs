//! The start of an episode: its fault pattern and timing, the start state, and the per-episode draws of
//! the scenario (parameters, motor lag, sensor bias, wind and gusts, delays), in a fixed order from the
//! environment's own generator. With every scenario part off, the draws are exactly `QuadCone-v0`'s.

use std::f64::consts::PI;

use nalgebra::UnitQuaternion;
use rand::Rng;

use crate::analysis::HOVER_CONE_ANGLES;
use crate::model::{rest_state, Model, CONE_ANGLE, CONE_RATE, POS, QUAT, RATES, ROTOR_RATE, VEL};

use super::action::nominal_rates;
use super::config::{EnvConfig, Mode};
use super::delay::DelayLine;
use super::faults::{self, ArmFaults};
use super::observe::{observe, observed_motor_rates, write_loop, N_TERMS};
use super::slot::Slot;
use super::task::{Outcome, Reference, Task};

/// Resets a slot: draws its start (or takes the nominal start when `perturb` is false) and the
/// episode's scenario.
pub fn reset_slot(cfg: &EnvConfig, nominal: &Model, slot: &mut Slot, perturb: bool) {
    let rng = &mut slot.rng;
    // Which rotor motors fail this episode, and whether from the first step.
    let pending = if cfg.mode == Mode::Healthy {
        [false; 4]
    } else {
        cfg.faults.draw_failed(rng)
    };
    let p_start = cfg.fault_at_start_probability;
    let at_start = match cfg.mode {
        Mode::Healthy => false,
        Mode::RotorLoss => true,
        Mode::FaultInjection => p_start >= 1.0 || (p_start > 0.0 && rng.random::<f64>() < p_start),
    };
    let arm_faults = ArmFaults {
        pending,
        active: at_start,
    };
    let failed = arm_faults.failed();

    let mut y = rest_state();
    let mut u = |lo: f64, hi: f64| {
        if perturb {
            rng.random_range(lo..hi)
        } else {
            0.5 * (lo + hi)
        }
    };
    for k in 0..3 {
        y[POS + k] = cfg.target[k] + u(-0.1, 0.1);
    }
    for k in 0..3 {
        y[VEL + k] = u(-0.1, 0.1);
    }
    let deg = PI / 180.0;
    let q = UnitQuaternion::from_euler_angles(
        u(-5.0 * deg, 5.0 * deg),
        u(-5.0 * deg, 5.0 * deg),
        u(-10.0 * deg, 10.0 * deg),
    );
    y[QUAT] = q.w;
    y[QUAT + 1] = q.i;
    y[QUAT + 2] = q.j;
    y[QUAT + 3] = q.k;
    for k in 0..3 {
        y[RATES + k] = u(-0.1, 0.1);
    }
    // Cone motors of failed rotors spin in phase (the fault hover of eq. 30-33), at a common random phase.
    let phase = if failed.iter().any(|f| *f) && perturb {
        u(0.0, 2.0 * PI)
    } else {
        0.0
    };
    for k in 0..4 {
        let nominal_angle = if failed[k] { phase } else { HOVER_CONE_ANGLES[k] };
        y[CONE_ANGLE + k] = nominal_angle + u(-0.05, 0.05);
    }
    let rates = faults::apply(
        &cfg.faults,
        &arm_faults,
        &nominal_rates(&cfg.params, failed),
        cfg.allow_reverse_cone,
    );
    y[CONE_RATE..CONE_RATE + 4].copy_from_slice(&rates[..4]);
    y[ROTOR_RATE..ROTOR_RATE + 4].copy_from_slice(&rates[4..]);
    slot.fault_step = if cfg.mode == Mode::FaultInjection && !at_start {
        let (lo, hi) = cfg.fault_steps();
        Some(slot.rng.random_range(lo as u32..=hi as u32))
    } else {
        None
    };

    // The scenario's per-episode draws, each only when its part is switched on.
    if cfg.randomizes_model() {
        slot.params = cfg
            .randomization
            .draw(&cfg.params, cfg.actuators.motor_tau_range, &mut slot.rng);
        // The draws stay inside the validated ranges (relative half-widths below 1), so the model is valid.
        slot.model = Model::new(slot.params).expect("randomised parameters are valid");
    } else if slot.params != cfg.params {
        slot.params = cfg.params;
        slot.model = nominal.clone();
    }
    slot.bias = cfg.sensors.draw_bias(&mut slot.rng);
    slot.weather = cfg
        .disturbances
        .draw(slot.params.mass * slot.params.gravity, &mut slot.rng);
    slot.delays = cfg.latency.draw(cfg.params.dt, &mut slot.rng);
    // The reference last, so that every earlier draw is the hover task's on the same seed.
    slot.reference = match cfg.task {
        Task::Hover => Reference::Fixed { centre: cfg.target },
        Task::Track => cfg.track.draw(cfg.target, &mut slot.rng),
        Task::Land => {
            // The start's height replaces the target's: the start is drawn about (x, y, h) over the pad.
            let h = cfg.land.draw_height(perturb, &mut slot.rng);
            y[POS + 2] += h - cfg.target[2];
            Reference::Descent(cfg.land.descent([cfg.target[0], cfg.target[1]], h))
        }
    };
    slot.touchdown = None;
    slot.outcome = Outcome::Flying;
    slot.delay = DelayLine::filled(rates);

    slot.state = y;
    slot.steps = 0;
    slot.faults = arm_faults;
    slot.done = false;
    let sensed = cfg.sensors.sense(
        &slot.state,
        &observed_motor_rates(cfg, &slot.state, &rates),
        &slot.bias,
        &mut slot.rng,
    );
    let out = &mut slot.out;
    out.applied = rates;
    out.reward = 0.0;
    out.terms = [0.0; N_TERMS];
    out.terminated = false;
    out.truncated = false;
    out.diverged = false;
    out.reset = true;
    out.obs = observe(cfg, &sensed, failed, &slot.reference, 0.0);
    if cfg.action_history > 0 {
        // The commands before the episode: the zero action (within 10 % of the start's hover rates).
        slot.actions = DelayLine::filled([0.0; 8]);
    }
    if slot.delays.observation > 0 {
        // Before the episode the vehicle was at its start: the line is filled with its observation.
        slot.observations = DelayLine::filled(out.obs);
    }
    if cfg.observe_loop {
        write_loop(cfg, &slot.delays, &slot.params, &mut out.obs);
    }
}
