//! The core of the `QuadCone-v0` and `QuadCone-v1` environments for N environments stepped in one
//! call: the task configuration and its presets (`config`), faults per arm (`faults`), the action
//! mapping with the admissible-region clipping of eq. 37 (`action`), the actuation delay (`delay`),
//! sensors (`sensors`), domain randomisation (`randomize`), wind and gusts (`disturbances`), the start
//! (`reset`), the observation's layout (`layout`), observation and reward (`observe`), and the
//! per-environment state and its snapshots (`slot`). The Python `QuadConeEnv` is the N = 1 case of this
//! code, the vector envs the N > 1 case.
//!
//! Every random draw (the start, the fault pattern and instant, the episode's parameters, sensor noise,
//! gusts) comes from a per-environment ChaCha12 generator (the engine of rand's `StdRng`) seeded from
//! the seed given to reset; its stream position is part of an environment's snapshot, so a restored
//! copy continues exactly.

pub mod action;
pub mod config;
pub mod delay;
pub mod disturbances;
pub mod faults;
pub mod layout;
pub mod observe;
pub mod randomize;
pub mod reset;
pub mod sensors;
pub mod slot;
pub mod task;

use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

use crate::batch::Workers;
use crate::model::{External, Inputs, Model, State, ROTOR_RATE};
use crate::params::Error;

pub use action::{map_action, nominal_rates, ACT_LEN};
pub use config::{Autoreset, EnvConfig, Mode, Value, DIVERGENCE_BOUND};
pub use layout::{ObservationLayout, OBS_LEN_V0, OBS_MAX, RATE_BOUND, VEL_BOUND};
pub use observe::{distance, observe, reward_terms, N_TERMS, REWARD_TERMS};
pub use slot::{FinalInfo, Slot, StepOut};
pub use task::{Goal, Outcome, Reference, Task, Touchdown};

use task::land;

use delay::{cuts, observation_tap};
use observe::{diverged, observed_motor_rates, write_action_history, write_loop};
use reset::reset_slot;
use slot::{Snapshot, SNAPSHOT_FORMAT, SNAPSHOT_VERSION, SNAPSHOT_VERSIONS_READ};

/// The environments of a batch, their nominal model and their worker threads.
pub struct EnvCore {
    cfg: EnvConfig,
    model: Model,
    slots: Vec<Slot>,
    workers: Workers,
}

impl EnvCore {
    /// Validates `cfg` and builds `n` environments on `threads` worker threads.
    pub fn new(cfg: EnvConfig, n: usize, threads: usize) -> Result<Self, Error> {
        if n == 0 {
            return Err(Error::invalid("num_envs", n, "must be >= 1"));
        }
        let cfg = cfg.validated()?;
        let model = Model::new(cfg.params)?;
        // A count too large for memory is an error naming it, not an abort of the process.
        let mut slots = Vec::new();
        slots
            .try_reserve_exact(n)
            .map_err(|_| Error::memory("num_envs", n, n.saturating_mul(std::mem::size_of::<Slot>())))?;
        slots.extend((0..n as u64).map(|i| Slot::new(i, &model)));
        Ok(EnvCore {
            slots,
            cfg,
            model,
            workers: Workers::new(threads)?,
        })
    }

    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// The nominal vehicle's model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    pub fn slots_mut(&mut self) -> &mut [Slot] {
        &mut self.slots
    }

    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Every slot, serialised (a versioned JSON document).
    pub fn snapshot(&self) -> Vec<u8> {
        let s = Snapshot {
            format: SNAPSHOT_FORMAT.to_string(),
            version: SNAPSHOT_VERSION,
            slots: self.slots.iter().map(Slot::record).collect(),
        };
        serde_json::to_vec(&s).expect("a snapshot serialises")
    }

    /// Restores every slot from [`EnvCore::snapshot`] bytes of a core of the same size; nothing
    /// changes on error.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let s: Snapshot = serde_json::from_slice(bytes).map_err(|e| {
            Error::invalid(
                "snapshot",
                format!("{} bytes", bytes.len()),
                format!("not a snapshot: {e}"),
            )
        })?;
        if s.format != SNAPSHOT_FORMAT || !SNAPSHOT_VERSIONS_READ.contains(&s.version) {
            return Err(Error::invalid(
                "snapshot",
                format!("{:?} version {}", s.format, s.version),
                format!("need {SNAPSHOT_FORMAT:?} version 1 to {SNAPSHOT_VERSION}"),
            ));
        }
        if s.slots.len() != self.slots.len() {
            return Err(Error::invalid(
                "snapshot",
                format!("{} envs", s.slots.len()),
                format!("need {} envs", self.slots.len()),
            ));
        }
        let mut slots = self.slots.clone();
        for (slot, r) in slots.iter_mut().zip(&s.slots) {
            slot.restore(r, &self.cfg)?;
        }
        self.slots = slots;
        Ok(())
    }

    /// Re-seeds environment `i`'s generator.
    pub fn seed(&mut self, i: usize, seed: u64) {
        self.slots[i].rng = ChaCha12Rng::seed_from_u64(seed);
    }

    /// Resets environment `i`, drawing its start (or the nominal start when `perturb` is false).
    pub fn reset(&mut self, i: usize, perturb: bool) {
        reset_slot(&self.cfg, &self.model, &mut self.slots[i], perturb);
    }

    /// Maps one action in [−1, 1]⁸ to motor rates inside eq. 37, given which rotor motors have failed.
    pub fn map_action(&self, action: &[f64; ACT_LEN], failed: [bool; 4]) -> Inputs {
        map_action(&self.cfg, action, failed)
    }

    /// Checks an N × 8 action array: the right length and every entry finite.
    pub fn check_actions(&self, actions: &[f32]) -> Result<(), Error> {
        let expected = self.slots.len() * ACT_LEN;
        if actions.len() != expected {
            return Err(Error::invalid(
                "action",
                format!("{} values", actions.len()),
                format!("need {expected} (num_envs x 8)"),
            ));
        }
        if let Some(i) = actions.iter().position(|a| !a.is_finite()) {
            return Err(Error::invalid(
                "action",
                format!("{} at index {i}", actions[i]),
                "must be finite (out-of-range finite values are clipped to [-1, 1])",
            ));
        }
        Ok(())
    }

    /// Steps every environment with its row of `actions` (N × 8, each entry clipped to [−1, 1]).
    /// Nothing changes if the actions are rejected.
    pub fn step(&mut self, actions: &[f32], autoreset: Autoreset) -> Result<(), Error> {
        self.check_actions(actions)?;
        let cfg = &self.cfg;
        let model = &self.model;
        let rows: &[[f32; ACT_LEN]] = as_rows(actions);
        self.workers.for_each(&mut self.slots, rows, |slot, a| {
            step_slot(cfg, model, slot, a, autoreset)
        });
        Ok(())
    }
}

fn as_rows(actions: &[f32]) -> &[[f32; ACT_LEN]] {
    let (rows, rest) = actions.as_chunks::<ACT_LEN>();
    debug_assert!(rest.is_empty());
    rows
}

/// The fault strikes: failed rotor motors stop at once (Prop. 6: stuck at ϖ = 0; their cone motors
/// become speed motors), stuck cone motors stop.
fn strike(cfg: &EnvConfig, slot: &mut Slot) {
    slot.faults.active = true;
    for k in 0..4 {
        if slot.faults.pending[k] {
            slot.state[ROTOR_RATE + k] = 0.0;
        }
        if cfg.faults.stuck_cones[k] {
            slot.state[crate::model::CONE_RATE + k] = 0.0;
        }
    }
}

/// Integrates one control step: the commands through the delay line and the faults, under the
/// episode's external force and moment; returns the rates applied at the end of the step. With an
/// observation delay it also senses the state at its instant of the step and pushes that observation onto
/// the observation line. The shared nominal model serves unless the episode draws its own parameters (it
/// stays hot in cache).
fn integrate(cfg: &EnvConfig, nominal: &Model, slot: &mut Slot, command: &Inputs, failed: [bool; 4]) -> Inputs {
    let model = if cfg.randomizes_model() { &slot.model } else { nominal };
    let ext = if cfg.disturbances.is_active() {
        slot.weather.at((slot.steps as f64 + 0.5) * cfg.control_dt())
    } else {
        External::NONE
    };
    let d = slot.delays.action;
    let s = cfg.substeps;
    let observation_delay = slot.delays.observation;
    if d == 0 && observation_delay == 0 {
        let u = faults::apply(&cfg.faults, &slot.faults, command, cfg.allow_reverse_cone);
        let at = Clock {
            steps: slot.steps,
            done: 0,
        };
        run(cfg, model, &mut slot.state, &mut slot.touchdown, at, &u, s, &ext);
        return u;
    }
    // The step is cut where the command changes and, with an observation delay, where it senses. Physics
    // step j of the control step runs the command issued floor((j − d)/S) control steps from now: age
    // ceil(d/S) for j < d mod S (when that is non-zero), else floor(d/S).
    slot.delay.push(*command);
    let (sense_at, _) = observation_tap(observation_delay, s);
    let (whole, part) = (d / s, d % s);
    let (cut, n_cuts) = cuts(d, sense_at, s);
    let mut done = 0;
    let mut last = *command;
    for &at in &cut[..n_cuts] {
        let age = if done < part { whole + 1 } else { whole };
        last = faults::apply(&cfg.faults, &slot.faults, slot.delay.back(age), cfg.allow_reverse_cone);
        let clock = Clock {
            steps: slot.steps,
            done,
        };
        let touched = run(
            cfg,
            model,
            &mut slot.state,
            &mut slot.touchdown,
            clock,
            &last,
            at - done,
            &ext,
        );
        done = at;
        // A touchdown ends the step at its physics step; a sensing still due senses the state there.
        if observation_delay > 0 && (at == sense_at || (touched && done < sense_at)) {
            // A state that diverged inside the step is not sensed: the line repeats the last observation
            // (the end of the step terminates the episode).
            let obs = if diverged(&slot.state) {
                *slot.observations.back(0)
            } else {
                let rates = observed_motor_rates(cfg, &slot.state, &last);
                let t = cfg.time_at(slot.steps as usize * s + at);
                observe(
                    cfg,
                    &cfg.sensors.sense(&slot.state, &rates, &slot.bias, &mut slot.rng),
                    failed,
                    &slot.reference,
                    t,
                )
            };
            slot.observations.push(obs);
        }
        if touched {
            break;
        }
    }
    last
}

/// Where a run of physics steps starts: after `steps` control steps and `done` physics steps of this one.
#[derive(Clone, Copy)]
struct Clock {
    steps: u32,
    done: usize,
}

/// Runs `n` physics steps of `u`: in one call, or, with the landing task, one at a time until the vehicle's
/// lowest point reaches the ground, where it records the touchdown and stops (returning true).
#[allow(clippy::too_many_arguments)]
fn run(
    cfg: &EnvConfig,
    model: &Model,
    y: &mut State,
    touchdown: &mut Option<Touchdown>,
    at: Clock,
    u: &Inputs,
    n: usize,
    ext: &External,
) -> bool {
    if cfg.task != Task::Land {
        model.step_external(y, u, n, ext);
        return false;
    }
    // The episode's own vehicle (`model` is the slot's when its parameters are drawn).
    let arm = model.params().arm_length;
    let points = land::contact_points(arm, cfg.land.landing_gear);
    // No contact point is farther from the centre than `reach`: above it, no lowest point to look for.
    let reach = arm.hypot(cfg.land.landing_gear);
    let mut before = *y;
    let contact = std::cell::Cell::new(None);
    let mut watch = |s: &State| {
        if s[crate::model::POS + 2] > reach {
            before = *s;
            return false;
        }
        let (height, point) = land::lowest(s, &points);
        if height <= 0.0 && !diverged(s) {
            contact.set(Some(point));
            return true;
        }
        before = *s;
        false
    };
    let radius = cfg.land.ground_effect_radius;
    let ran = if radius > 0.0 {
        // The ground effect depends on the heights: the extra thrust is updated at every physics step.
        let mut ran = 0;
        while ran < n && contact.get().is_none() {
            let g = land::ground_effect(model, y, radius);
            let e = External {
                force: ext.force + g.force,
                moment: ext.moment + g.moment,
            };
            ran += model.step_watched(y, u, 1, &e, &mut watch);
        }
        ran
    } else {
        model.step_watched(y, u, n, ext, &mut watch)
    };
    let Some(point) = contact.get() else {
        return false;
    };
    let dt = cfg.params.dt;
    let step = at.steps as usize * cfg.substeps + at.done + ran - 1;
    let fraction = land::contact_fraction(&before, y, &points[point], dt);
    *touchdown = Some(Touchdown::between(
        &before,
        y,
        fraction,
        dt,
        cfg.time_at(step),
        step as u64 + 1,
        [cfg.target[0], cfg.target[1]],
    ));
    true
}

fn step_slot(cfg: &EnvConfig, model: &Model, slot: &mut Slot, action: &[f32; ACT_LEN], autoreset: Autoreset) {
    if slot.done && autoreset == Autoreset::NextStep {
        reset_slot(cfg, model, slot, true);
        return;
    }
    slot.out.reset = false;
    if slot.fault_step == Some(slot.steps) && !slot.faults.active {
        strike(cfg, slot);
    }
    let failed = slot.faults.failed();
    let mut a = [0.0f64; ACT_LEN];
    for k in 0..ACT_LEN {
        a[k] = action[k] as f64;
    }
    let command = map_action(cfg, &a, failed);
    if cfg.action_history > 0 {
        slot.actions.push(std::array::from_fn(|k| a[k].clamp(-1.0, 1.0) as f32));
    }
    let before = slot.state;
    let u = integrate(cfg, model, slot, &command, failed);
    slot.steps += 1;
    slot.out.applied = u;
    if diverged(&slot.state) {
        // A non-finite state never reaches an observation: keep the last finite one and terminate.
        slot.state = before;
        let out = &mut slot.out;
        out.diverged = true;
        out.terminated = true;
        out.truncated = false;
        out.reward = 0.0;
        out.terms = [0.0; N_TERMS];
        if cfg.task == Task::Land {
            slot.touchdown = None;
            slot.outcome = Outcome::Diverged;
        }
    } else {
        let t = cfg.time_at(slot.steps as usize * cfg.substeps);
        let goal = slot.reference.at(t);
        let obs = if slot.delays.observation == 0 {
            let sensed = cfg.sensors.sense(
                &slot.state,
                &observed_motor_rates(cfg, &slot.state, &u),
                &slot.bias,
                &mut slot.rng,
            );
            observe(cfg, &sensed, failed, &slot.reference, t)
        } else {
            // `integrate` sensed this step's observation; the policy sees the one of `age` steps ago.
            *slot
                .observations
                .back(observation_tap(slot.delays.observation, cfg.substeps).1)
        };
        let out = &mut slot.out;
        out.diverged = false;
        out.terms = reward_terms(cfg, &slot.state, &goal);
        if cfg.task == Task::Land {
            out.terminated = land_ending(cfg, &slot.state, slot.touchdown, &mut slot.outcome);
            if let Some(touchdown) = slot.touchdown {
                // The touchdown bonus: the alive bonus of the steps left, scaled by the touchdown's quality
                // (so that landing well is worth what hovering to the time limit is, and nothing pays for
                // staying up), and by `touchdown_miss_bonus` for a touchdown that does not land.
                out.terms[0] += cfg.max_steps.saturating_sub(slot.steps) as f64 * touchdown.bonus(cfg.land.miss_bonus);
            }
        } else {
            out.terminated = distance(&goal, &slot.state) > cfg.terminate_distance;
        }
        out.reward = out.terms.iter().sum();
        out.truncated = !out.terminated && cfg.max_steps > 0 && slot.steps >= cfg.max_steps;
        if out.truncated && cfg.task == Task::Land {
            slot.outcome = Outcome::Airborne;
        }
        out.obs = obs;
        if cfg.observe_loop {
            write_loop(cfg, &slot.delays, &slot.params, &mut out.obs);
        }
        if cfg.action_history > 0 {
            write_action_history(cfg, &slot.actions, &mut out.obs);
        }
    }
    slot.done = slot.out.terminated || slot.out.truncated;
    if slot.done && autoreset == Autoreset::SameStep {
        let kept = slot.out;
        let goal = slot.goal(cfg);
        let final_info = FinalInfo {
            terminated: kept.terminated,
            truncated: kept.truncated,
            diverged: kept.diverged,
            steps: slot.steps,
            distance: distance(&goal, &slot.state),
            applied: kept.applied,
            terms: kept.terms,
            failed: slot.failed(),
            fault_step: slot.fault_step,
            state: slot.state,
            reference: goal.position,
            touchdown: slot.touchdown,
            outcome: slot.outcome,
        };
        reset_slot(cfg, model, slot, true);
        let out = &mut slot.out;
        out.final_obs = kept.obs;
        out.final_info = final_info;
        out.reward = kept.reward;
        out.terms = kept.terms;
        out.terminated = kept.terminated;
        out.truncated = kept.truncated;
        out.reset = true;
    }
}

/// The landing task's termination: a touchdown, or leaving the flight volume (a cylinder of radius
/// `terminate_distance` about the pad, up to the ceiling); sets the episode's outcome when it ends.
fn land_ending(cfg: &EnvConfig, y: &State, touchdown: Option<Touchdown>, outcome: &mut Outcome) -> bool {
    use crate::model::POS;
    if let Some(t) = touchdown {
        *outcome = t.outcome();
        return true;
    }
    let off = (y[POS] - cfg.target[0]).hypot(y[POS + 1] - cfg.target[1]);
    if off > cfg.terminate_distance || y[POS + 2] > cfg.land.ceiling() {
        *outcome = Outcome::LeftVolume;
        return true;
    }
    false
}
