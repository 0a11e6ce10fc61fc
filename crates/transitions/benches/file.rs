//! Encoding, decoding, saving and loading a transition set of acrobot size: 240,000 transitions
//! of a 4-dimensional state in episodes of 500 steps.

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fqi_transitions::{Status, TransitionSet};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn acrobot_sized_set() -> TransitionSet {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut set = TransitionSet::new(4, 5).expect("valid dimensions");
    let mut state = [0.0; 4];
    for i in 0..240_000usize {
        let next: [f64; 4] = std::array::from_fn(|_| rng.random_range(-10.0..10.0));
        set.push(
            &state,
            rng.random_range(0..5),
            -1.0,
            &next,
            Status::Continuing,
        )
        .expect("finite values");
        state = next;
        if i % 500 == 499 {
            set.end_episode().expect("an open episode");
        }
    }
    set
}

fn file(c: &mut Criterion) {
    let set = acrobot_sized_set();
    let bytes = set.to_bytes().expect("encodes");
    let dir = std::env::temp_dir().join(format!("fqi-transitions-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch directory");
    let path = dir.join("acrobot.fqt");

    let mut group = c.benchmark_group("fqt_240k_4d");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.sample_size(20);
    group.bench_function("to_bytes", |b| b.iter(|| black_box(&set).to_bytes()));
    group.bench_function("from_bytes", |b| {
        b.iter(|| TransitionSet::from_bytes(black_box(&bytes)))
    });
    group.bench_function("save", |b| b.iter(|| black_box(&set).save(&path)));
    set.save(&path).expect("saves");
    group.bench_function("load", |b| b.iter(|| TransitionSet::load(&path)));
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, file);
criterion_main!(benches);
