//! Property-based checks (proptest) over random states, inputs and parameters: no panic, outputs finite
//! or reported, unit quaternions, applied inputs inside eq. 37.

use proptest::prelude::*;
use quadcone_gym::analysis::clip_admissible;
use quadcone_gym::env::{Autoreset, EnvConfig, EnvCore, Mode, ACT_LEN, DIVERGENCE_BOUND};
use quadcone_gym::model::{is_finite, CONE_RATE, QUAT, RATES, ROTOR_RATE, STATE_LEN};
use quadcone_gym::{Model, Params};

fn any_state() -> impl Strategy<Value = [f64; STATE_LEN]> {
    (
        prop::array::uniform25(-1e4f64..1e4),
        prop::array::uniform4(-1.0f64..1.0),
    )
        .prop_map(|(mut y, q)| {
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-3);
            for k in 0..4 {
                y[QUAT + k] = if n > 1e-3 {
                    q[k] / n
                } else if k == 0 {
                    1.0
                } else {
                    0.0
                };
            }
            y
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn stepping_never_panics_and_keeps_a_unit_quaternion(
        y0 in any_state(),
        u in prop::array::uniform8(-3000.0f64..3000.0),
        phi in 0.0f64..0.785,
        dt in 1e-5f64..1e-2,
    ) {
        let model = Model::new(Params { phi, dt, ..Params::default() }).unwrap();
        let mut y = y0;
        model.step(&mut y, &u, 3);
        if is_finite(&y) {
            let n: f64 = y[QUAT..QUAT + 4].iter().map(|v| v * v).sum::<f64>().sqrt();
            prop_assert!((n - 1.0).abs() < 1e-12, "quaternion norm {}", n);
        }
        // Ideal motors run at the command saturated to the motor ranges of eq. 2: |θ̇| ≤ 2000 and
        // 0 ≤ ϖ ≤ 2000 rad/s (the default limits), the command itself where it lies inside.
        for k in 0..4 {
            let (c, w) = (y[CONE_RATE + k], y[ROTOR_RATE + k]);
            prop_assert!(c.abs() <= 2000.0 && (0.0..=2000.0).contains(&w), "applied {} {}", c, w);
            if u[k].abs() <= 2000.0 {
                prop_assert_eq!(c, u[k]);
            }
            if (0.0..=2000.0).contains(&u[4 + k]) {
                prop_assert_eq!(w, u[4 + k]);
            }
        }
    }

    #[test]
    fn clipping_lands_inside_eq_37_and_is_a_projection(
        c in -1e5f64..1e5, w in -1e5f64..1e5, failed: bool, reverse: bool,
    ) {
        let (cc, ww) = clip_admissible(c, w, failed, reverse);
        // Eq. 37 written out: ϖ ≥ 10|θ̇| while the rotor works; ϖ = 0 (and θ̇ ≥ 0 by Fig. 15) after.
        if failed {
            prop_assert_eq!(ww, 0.0);
            prop_assert!(reverse || cc >= 0.0);
        } else {
            prop_assert!(ww >= 10.0 * cc.abs(), "({}, {}) -> ({}, {})", c, w, cc, ww);
        }
        prop_assert_eq!(clip_admissible(cc, ww, failed, reverse), (cc, ww));
        let inside = if failed { w == 0.0 && (reverse || c >= 0.0) } else { w >= 10.0 * c.abs() };
        if inside {
            prop_assert_eq!((cc, ww), (c, w));
        }
    }

    #[test]
    fn env_outputs_are_finite_and_inputs_admissible(
        mode in prop::sample::select(vec![Mode::Healthy, Mode::RotorLoss, Mode::FaultInjection]),
        actions in prop::collection::vec(prop::array::uniform8(-10.0f32..10.0), 1..40),
        seed: u64,
        phi in 0.0f64..0.7,
    ) {
        let cfg = EnvConfig {
            mode,
            params: Params { phi, ..Params::default() },
            fault_window: (0.0, 0.2),
            max_steps: 1000,
            ..EnvConfig::default()
        };
        let mut core = EnvCore::new(cfg, 1, 1).unwrap();
        core.seed(0, seed);
        core.reset(0, true);
        for a in &actions {
            core.step(a, Autoreset::Disabled).unwrap();
            let s = &core.slots()[0];
            prop_assert!(s.out.obs.iter().all(|v| v.is_finite()));
            prop_assert!(s.out.reward.is_finite());
            prop_assert!(is_finite(&s.state));
            for k in 0..4 {
                let (c, w) = (s.out.applied[k], s.out.applied[4 + k]);
                if s.any_failed() {
                    prop_assert!(w == 0.0 && c >= 0.0, "failed arm {}: ({}, {})", k, c, w);
                } else {
                    prop_assert!(w >= 10.0 * c.abs(), "arm {}: ({}, {})", k, c, w);
                }
            }
            // The rotors are failed exactly when the mode says so.
            match mode {
                Mode::Healthy => prop_assert!(!s.any_failed()),
                Mode::RotorLoss => prop_assert!(s.any_failed()),
                Mode::FaultInjection => prop_assert_eq!(s.any_failed(), s.steps > s.fault_step.unwrap()),
            }
            if s.done {
                break;
            }
        }
        prop_assert_eq!(actions[0].len(), ACT_LEN);
    }

    #[test]
    fn states_that_diverge_during_integration_are_reported_not_returned(
        rates in prop::array::uniform3(2e5f64..9e5),
        signs in prop::array::uniform3(any::<bool>()),
        seed: u64,
    ) {
        // Body rates inside the divergence bound (1e6) about no principal axis: the gyroscopic
        // terms blow up within the step's integration.
        let cfg = EnvConfig { target: [0.0; 3], ..EnvConfig::default() };
        let mut core = EnvCore::new(cfg, 1, 1).unwrap();
        core.seed(0, seed);
        core.reset(0, true);
        let obs_before = core.slots()[0].out.obs;
        let mut y = core.slots()[0].state;
        for k in 0..3 {
            y[RATES + k] = if signs[k] { rates[k] } else { -rates[k] };
        }
        prop_assert!(y.iter().all(|v| v.abs() < DIVERGENCE_BOUND));
        core.slots_mut()[0].state = y;
        core.step(&[0.0; 8], Autoreset::Disabled).unwrap();
        let s = &core.slots()[0];
        prop_assert!(s.out.diverged && s.out.terminated);
        prop_assert_eq!(s.out.obs, obs_before);
        prop_assert_eq!(s.state, y);
    }
}
