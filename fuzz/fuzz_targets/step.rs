//! Fuzz target: arbitrary bytes become parameters, a state, motor commands and env actions; stepping
//! must never panic, and the env must never return a non-finite observation or an inadmissible input.
//!
//! Run: `cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run step -- -max_total_time=60`
#![no_main]

use libfuzzer_sys::fuzz_target;
use quadcone_gym::analysis::is_admissible;
use quadcone_gym::env::{Autoreset, EnvConfig, EnvCore, Mode};
use quadcone_gym::model::{is_finite, STATE_LEN};
use quadcone_gym::{Model, Params};

fn f64s(data: &[u8]) -> impl Iterator<Item = f64> + '_ {
    data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap()))
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 8 * (3 + STATE_LEN + 8) + 1 {
        return;
    }
    let mut it = f64s(&data[1..]);
    let mut p = Params::default();
    p.phi = it.next().unwrap();
    p.dt = it.next().unwrap();
    p.k_f = it.next().unwrap();
    let mut y = [0.0; STATE_LEN];
    for v in y.iter_mut() {
        *v = it.next().unwrap();
    }
    let mut u = [0.0; 8];
    for v in u.iter_mut() {
        *v = it.next().unwrap();
    }
    // The simulator: invalid parameters are errors, any state steps without panicking.
    if let Ok(model) = Model::new(p) {
        model.step(&mut y, &u, (data[0] % 4) as usize);
    }
    // The env core: any finite action is clipped and mapped into eq. 37; non-finite ones are errors.
    let mode = [Mode::Healthy, Mode::RotorLoss, Mode::FaultInjection][(data[0] % 3) as usize];
    let base = if data[0] & 16 != 0 { EnvConfig::v1() } else { EnvConfig::default() };
    let cfg = EnvConfig {
        mode,
        fault_window: (0.0, 0.1),
        max_steps: 20,
        allow_reverse_cone: data[0] & 8 != 0,
        ..base
    };
    let mut core = EnvCore::new(cfg, 1, 1).unwrap();
    core.seed(0, data.len() as u64);
    core.reset(0, true);
    let actions: Vec<f32> = u.iter().map(|v| *v as f32).collect();
    let result = core.step(&actions, Autoreset::Disabled);
    if actions.iter().all(|a| a.is_finite()) {
        result.unwrap();
        let s = &core.slots()[0];
        assert!(s.out.obs.iter().all(|v| v.is_finite()));
        assert!(is_finite(&s.state));
        for k in 0..4 {
            let (c, w) = (s.out.applied[k], s.out.applied[4 + k]);
            assert!(is_admissible(c, w, s.failed()[k], data[0] & 8 != 0));
        }
    } else {
        assert!(result.is_err());
    }
});
