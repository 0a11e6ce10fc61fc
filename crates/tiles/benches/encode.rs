//! Tile encoding: one state at a time (both paper layouts) and in batches.
//!
//! Every measurement encodes a fixed set of random states drawn from the plant's box (seeded
//! ChaCha8), so that branch prediction sees realistic inputs; throughput is per state, so
//! criterion reports the time per state (model.md §8: `tile_encode_ns_acrobot` ≤ 40 ns).

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fqi_tiles::{Layout, LayoutParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N_STATES: usize = 4096;

/// `N_STATES` states drawn uniformly from the layout's box, row-major.
fn states(layout: &Layout, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dims = &layout.params().dims;
    (0..N_STATES)
        .flat_map(|_| {
            dims.iter()
                .map(|d| rng.random_range(d.lo..d.hi))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The straightforward encoder, for the ratio: per grid and dimension, the floor of model.md §3's
/// formula with a division, from the layout's public offsets.
struct Reference {
    dims: Vec<fqi_tiles::DimensionParams>,
    offsets: Vec<f64>,
    n_grids: usize,
    n_actions: u32,
}

impl Reference {
    fn new(layout: &Layout) -> Self {
        let d = layout.dim();
        Self {
            dims: layout.params().dims.clone(),
            offsets: (0..layout.n_grids())
                .flat_map(|k| (0..d).map(move |j| (k, j)))
                .map(|(k, j)| layout.offset(k, j))
                .collect(),
            n_grids: layout.n_grids(),
            n_actions: layout.n_actions() as u32,
        }
    }

    fn encode_base(&self, state: &[f64], out: &mut [u32]) {
        let d = self.dims.len();
        for (k, o) in out.iter_mut().enumerate().take(self.n_grids) {
            let mut index = 0u32;
            let mut per_grid = 1u32;
            for (j, dim) in self.dims.iter().enumerate() {
                let n = dim.resolution;
                let w = (dim.hi - dim.lo) / f64::from(n);
                let x = if dim.wraps {
                    state[j]
                } else {
                    state[j].clamp(dim.lo, dim.hi)
                };
                let c = ((x - dim.lo + self.offsets[k * d + j]) / w).floor() as i64;
                let (c, cells) = if dim.wraps {
                    (c.rem_euclid(i64::from(n)) as u32, n)
                } else {
                    (c.clamp(0, i64::from(n)) as u32, n + 1)
                };
                index = index * cells + c;
                per_grid *= cells;
            }
            *o = (k as u32 * per_grid + index) * self.n_actions;
        }
    }
}

fn single(c: &mut Criterion) {
    let mut group = c.benchmark_group("encode_one_state");
    group.throughput(Throughput::Elements(N_STATES as u64));
    for (name, params) in [
        ("mountain_car", LayoutParams::mountain_car()),
        ("acrobot", LayoutParams::acrobot()),
        (
            "acrobot_hashed",
            LayoutParams::acrobot().with_hash_table_size(1 << 16),
        ),
    ] {
        let layout = params.check().unwrap();
        let states = states(&layout, 1);
        let d = layout.dim();
        let mut out = vec![0u32; layout.n_grids()];
        group.bench_function(format!("{name}/encode_base"), |b| {
            b.iter(|| {
                let mut sum = 0u32;
                for state in states.chunks_exact(d) {
                    layout.encode_base(black_box(state), &mut out);
                    sum = sum.wrapping_add(out[0]);
                }
                sum
            })
        });
        if !layout.is_hashed() {
            let reference = Reference::new(&layout);
            group.bench_function(format!("{name}/reference_float"), |b| {
                b.iter(|| {
                    let mut sum = 0u32;
                    for state in states.chunks_exact(d) {
                        reference.encode_base(black_box(state), &mut out);
                        sum = sum.wrapping_add(out[0]);
                    }
                    sum
                })
            });
        }
        group.bench_function(format!("{name}/features_iter"), |b| {
            b.iter(|| {
                let mut sum = 0u32;
                for state in states.chunks_exact(d) {
                    sum = layout
                        .features(black_box(state), 1)
                        .fold(sum, u32::wrapping_add);
                }
                sum
            })
        });
    }
    group.finish();
}

fn batch(c: &mut Criterion) {
    let mut group = c.benchmark_group("encode_batch");
    group.throughput(Throughput::Elements(N_STATES as u64));
    for (name, params) in [
        ("mountain_car", LayoutParams::mountain_car()),
        ("acrobot", LayoutParams::acrobot()),
    ] {
        let layout = params.check().unwrap();
        let states = states(&layout, 2);
        let actions: Vec<u32> = (0..N_STATES as u32)
            .map(|i| i % layout.n_actions() as u32)
            .collect();
        group.bench_function(format!("{name}/encode_base_batch"), |b| {
            b.iter(|| layout.encode_base_batch(black_box(&states)))
        });
        group.bench_function(format!("{name}/encode_batch"), |b| {
            b.iter(|| layout.encode_batch(black_box(&states), black_box(&actions)))
        });
    }
    group.finish();
}

criterion_group!(benches, single, batch);
criterion_main!(benches);
