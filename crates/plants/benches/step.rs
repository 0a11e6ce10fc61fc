//! Plant steps per second (model.md §8 P5): acrobot, mountain car one at a time, mountain car batched
//! over 1000 episodes.
#![allow(missing_docs)] // criterion_group! generates an undocumented function.

use criterion::{Criterion, Throughput, black_box, criterion_group, criterion_main};
use fqi_plants::{Acrobot, MountainCar, Plant, Status, Step};
use nalgebra::{Vector2, Vector4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Mountain car states spread over the region that episodes visit (both branches of the hill).
fn car_states(n: usize) -> Vec<Vector2<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    (0..n)
        .map(|_| Vector2::new(rng.random_range(-1.2..0.9), rng.random_range(-2.0..2.0)))
        .collect()
}

/// One acrobot step per state, 1000 states.
fn acrobot(c: &mut Criterion) {
    let plant = Acrobot::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let states: Vec<Vector4<f64>> = (0..1000)
        .map(|_| {
            Vector4::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-5.0..5.0),
                rng.random_range(-10.0..10.0),
            )
        })
        .collect();
    let mut group = c.benchmark_group("acrobot");
    group.throughput(Throughput::Elements(states.len() as u64));
    group.bench_function("step", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for (k, s) in states.iter().enumerate() {
                sum += plant.step(black_box(s), k % 3).next_state[0];
            }
            sum
        })
    });
    group.finish();
}

/// Mountain car steps: one at a time, chained in episodes, and batched.
fn mountain_car(c: &mut Criterion) {
    let plant = MountainCar::paper();
    let states = car_states(1000);
    let actions: Vec<usize> = (0..states.len()).map(|k| (k / 3) % 2).collect();
    let mut group = c.benchmark_group("mountain_car");
    group.throughput(Throughput::Elements(states.len() as u64));
    group.bench_function("step", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for (s, &a) in states.iter().zip(&actions) {
                sum += plant.step(black_box(s), a).next_state[0];
            }
            sum
        })
    });
    // One episode after another, as an evaluation without batching steps it: each step depends
    // on the previous one.
    group.bench_function("episode", |b| {
        b.iter(|| {
            let mut s = Vector2::new(-0.3, 0.0);
            for (k, restart) in states.iter().enumerate() {
                let step = plant.step(&s, (k / 8) % 2);
                s = if step.status == Status::Continuing {
                    step.next_state
                } else {
                    *restart
                };
            }
            s
        })
    });
    let mut next = vec![
        Step {
            next_state: Vector2::zeros(),
            reward: 0.0,
            status: Status::Continuing,
        };
        states.len()
    ];
    group.bench_function("step_batch_1000", |b| {
        b.iter(|| {
            plant.step_batch(black_box(&states), &actions, &mut next);
            next[0].next_state[0]
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default();
    targets = acrobot, mountain_car
}
criterion_main!(benches);
