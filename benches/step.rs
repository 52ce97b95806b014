//! Cost of the simulation core: one derivative evaluation, one control step (10 RK4 substeps) of one
//! vehicle, and a batched control step at N = 1, 64, 1024, 4096 on 1 and 2 threads.
//!
//! Run with `cargo bench --bench step`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use quadcone_gym::analysis::{hover_inputs, HOVER_CONE_ANGLES};
use quadcone_gym::model::{rest_state, CONE_ANGLE};
use quadcone_gym::{Batch, Model, Params};

fn hover_state() -> quadcone_gym::State {
    let mut y = rest_state();
    y[CONE_ANGLE..CONE_ANGLE + 4].copy_from_slice(&HOVER_CONE_ANGLES);
    y
}

fn single(c: &mut Criterion) {
    let model = Model::new(Params::default()).unwrap();
    let u = hover_inputs(model.params());
    let mut y = hover_state();
    model.apply_commands(&mut y, &u);
    c.bench_function("derivative", |b| {
        b.iter(|| black_box(model.derivative(black_box(&y), black_box(&u))))
    });
    c.bench_function("control_step_10_substeps", |b| {
        let mut s = y;
        b.iter(|| {
            model.step(black_box(&mut s), black_box(&u), 10);
        })
    });
}

fn batched(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch_control_step");
    for threads in [1usize, 2] {
        for n in [1usize, 64, 1024, 4096] {
            let mut batch = Batch::new(Params::default(), n, threads).unwrap();
            for y in batch.states_mut() {
                *y = hover_state();
            }
            let u: Vec<f64> = (0..n).flat_map(|_| hover_inputs(&Params::default())).collect();
            group.throughput(Throughput::Elements(n as u64));
            group.bench_with_input(BenchmarkId::new(format!("threads_{threads}"), n), &n, |b, _| {
                b.iter(|| batch.step(black_box(&u), 10).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = single, batched
}
criterion_main!(benches);
