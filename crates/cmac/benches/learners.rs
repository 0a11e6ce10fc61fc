//! Criterion benches of the fit pass of each learner and of the target pass, at mountain-car size
//! (18,600 transitions, 10 grids, 2,420 features) and acrobot size (240,000 transitions, 20 grids,
//! 726,000 features), for the crate's passes and the plain loops of its rules
//! (`fqi_cmac::rules`), measured in the same run (model.md §8 P3).
//!
//! The clock is the benchmark thread's own CPU time (`/proc/thread-self/schedstat`, in ns; wall
//! time where that file is missing): a benchmark machine often runs other work at the same
//! time, and wall time would count the time the thread waits for a core. The
//! throughput line reads directly in ns per pattern update (fit) or per target (target pass).
//!
//! For the A-CMAC and AE-CMAC, `fast` is the weight-by-weight pass over the inputs' transposed
//! index (built by the warm-up fit and reused, as in every iteration after a round's first), and
//! `fast-first-of-round` includes building the index; for the LMS CMAC, `fast` runs on the
//! inputs' renumbered copy and `fast-first-of-round` includes renumbering.
//!
//! `cmac/blocked-B` is the LMS fit in blocks of B consecutive patterns, which breaks the
//! dependency of each pattern's sum on the previous pattern's updates: every pattern of a block
//! reads its sum from the weights as the block starts, then adds Σ_{k<j} c_kj δ_k, where c_kj
//! counts the features that patterns k and j of the block share (computed once, outside the
//! timing, as a round would reuse them in every iteration) and δ_k = α (y_k − Q̂(x_k)) is
//! pattern k's step; then the block's steps are added to the weights in pattern order. It is
//! rule (2) in exact arithmetic, with other rounding; the bench checks that it agrees with the
//! plain loop to 1e-9 of the largest weight, and compares it with `cmac/plain`: both written with checked
//! indexing, on the table's layout.
//!
//! Inputs: real random-action episodes of the plants of `fqi-plants` (the paper's first
//! exploration round) and of a swinging ε-greedy acrobot policy (standing in for later rounds),
//! encoded with the paper's `fqi-tiles` layouts.

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fqi_cmac::{Dims, FeatureMatrix, Learner, LearnerKind, LearnerParams, Order, RowLinks, rules};
use fqi_plants::{Acrobot, MountainCar, Plant};
use fqi_testing::ThreadCpuTime;
use fqi_tiles::LayoutParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One benchmark problem: training inputs, next-state bases, rewards, terminal flags.
struct Problem {
    name: &'static str,
    n_features: usize,
    n_grids: usize,
    n_actions: usize,
    inputs: FeatureMatrix,
    next_bases: FeatureMatrix,
    rewards: Vec<f64>,
    terminal: Vec<bool>,
}

/// Episodes of `plant` under `policy` (goal starts skipped: they hold no transition), encoded.
fn problem<P: Plant<D>, const D: usize>(
    name: &'static str,
    plant: &P,
    layout: &LayoutParams,
    policy: impl Fn(&[f64], &mut ChaCha8Rng) -> usize,
    n_transitions: usize,
    max_steps: usize,
) -> Problem {
    let layout = layout.check().unwrap();
    let n_grids = layout.n_grids();
    let mut rng = ChaCha8Rng::seed_from_u64(2007);
    let n_actions = layout.n_actions();
    let n_features = layout.n_features();
    let (mut inputs, mut next) = (Vec::with_capacity(n_transitions * n_grids), Vec::new());
    let (mut rewards, mut terminal) = (Vec::new(), Vec::new());
    let mut b = vec![0u32; n_grids];
    while rewards.len() < n_transitions {
        let mut state = plant.sample_start(&mut rng);
        if plant.is_goal(&state) {
            continue;
        }
        for _ in 0..max_steps {
            let action = policy(state.as_slice(), &mut rng);
            let step = plant.step(&state, action);
            layout.encode_base(state.as_slice(), &mut b);
            inputs.extend(b.iter().map(|&x| x + action as u32));
            layout.encode_base(step.next_state.as_slice(), &mut b);
            next.extend_from_slice(&b);
            rewards.push(step.reward);
            terminal.push(step.status.is_terminal());
            state = step.next_state;
            if step.status.is_terminal() || rewards.len() == n_transitions {
                break;
            }
        }
    }
    Problem {
        name,
        n_features,
        n_grids,
        n_actions,
        inputs: FeatureMatrix::from_vec(inputs, n_grids).unwrap(),
        next_bases: FeatureMatrix::from_vec(next, n_grids).unwrap(),
        rewards,
        terminal,
    }
}

fn problems() -> Vec<Problem> {
    let random2 = |_: &[f64], rng: &mut ChaCha8Rng| rng.random_range(0..2);
    let random3 = |_: &[f64], rng: &mut ChaCha8Rng| rng.random_range(0..3);
    // Later rounds explore ε-greedily on a learned policy that swings the acrobot up, and their
    // episodes cover far more of the state box than random ones: an energy-pumping policy
    // (torque along θ̇₁) with ε = 0.1 stands in for them.
    let swing = |s: &[f64], rng: &mut ChaCha8Rng| {
        if rng.random::<f64>() < 0.1 {
            rng.random_range(0..3)
        } else if s[2] > 0.0 {
            2
        } else {
            0
        }
    };
    let (acrobot, acrobot_layout) = (Acrobot::paper(), LayoutParams::acrobot());
    let mc_layout = LayoutParams::mountain_car();
    vec![
        problem(
            "mountain-car",
            &MountainCar::paper(),
            &mc_layout,
            random2,
            18_600,
            300,
        ),
        problem("acrobot", &acrobot, &acrobot_layout, random3, 240_000, 500),
        problem(
            "acrobot-swing",
            &acrobot,
            &acrobot_layout,
            swing,
            240_000,
            500,
        ),
    ]
}

/// A learner after one fit (warm weights, flags set) and the targets of the next iteration.
fn warmed(p: &Problem, params: &LearnerParams) -> (Learner, Vec<f64>) {
    let params = params.check().unwrap();
    let dims = Dims {
        n_features: p.n_features,
        n_grids: p.n_grids,
        n_actions: p.n_actions,
    };
    let mut l = Learner::new(&params, dims).unwrap();
    let minus_one = vec![-1.0; p.inputs.n_rows()];
    l.fit(&p.inputs, &minus_one).unwrap();
    let mut y = vec![0.0; p.inputs.n_rows()];
    l.q_function()
        .targets(&p.next_bases, &p.rewards, &p.terminal, 0.98, &mut y)
        .unwrap();
    (l, y)
}

fn fit_passes(c: &mut Criterion<ThreadCpuTime>) {
    let shuffled = LearnerParams {
        order: Order::Shuffled,
        shuffle_seed: 2007,
        ..LearnerParams::cmac()
    };
    for p in problems() {
        let mut group = c.benchmark_group(format!("fit/{}", p.name));
        group.sample_size(10);
        group.throughput(Throughput::Elements(p.inputs.n_rows() as u64 * 10));
        let consecutive = LearnerParams {
            order: Order::Consecutive,
            ..LearnerParams::acmac()
        };
        let learners = [
            ("cmac", LearnerParams::cmac()),
            ("acmac", LearnerParams::acmac()),
            ("aecmac", LearnerParams::aecmac()),
            ("acmac-consecutive", consecutive),
            ("aecmac-exact", LearnerParams::aecmac_exact()),
            ("cmac-shuffled", shuffled),
        ];
        for (name, params) in learners {
            let (start, y) = warmed(&p, &params);
            group.bench_function(BenchmarkId::new(name, "fast"), |b| {
                b.iter_batched_ref(
                    || start.clone(),
                    |l| l.fit(&p.inputs, &y).unwrap(),
                    BatchSize::LargeInput,
                )
            });
            if matches!(
                params.kind,
                LearnerKind::Cmac | LearnerKind::ACmac | LearnerKind::AeCmac
            ) {
                // The fast pass including the renumbering or the transposition of the inputs
                // (the first fit of a round).
                group.bench_function(BenchmarkId::new(name, "fast-first-of-round"), |b| {
                    b.iter_batched_ref(
                        || (start.clone(), p.inputs.clone()),
                        |(l, inputs)| l.fit(inputs, &y).unwrap(),
                        BatchSize::LargeInput,
                    )
                });
            }
            if params.kind != LearnerKind::AeCmacExact {
                group.bench_function(BenchmarkId::new(name, "plain"), |b| {
                    b.iter_batched_ref(
                        || start.clone(),
                        |l| rules::fit(l, &p.inputs, &y).unwrap(),
                        BatchSize::LargeInput,
                    )
                });
            }
        }
        let (start, y) = warmed(&p, &LearnerParams::cmac());
        let lms = LearnerParams::cmac();
        let (alpha, sweeps) = (lms.alpha, lms.n_duplicates as usize);
        let mut plain = start.clone();
        rules::fit(&mut plain, &p.inputs, &y).unwrap();
        for block in [8, 16] {
            let shared = Shared::of(&p.inputs, block);
            let mut w = start.q_function().weights().to_vec();
            blocked_lms(&mut w, &p.inputs, &y, alpha, sweeps, &shared);
            let reference = plain.q_function().weights();
            let largest = reference.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            let worst = w
                .iter()
                .zip(reference)
                .fold(0.0, |m: f64, (a, b)| m.max((a - b).abs()));
            assert!(
                worst <= 1e-9 * largest,
                "blocked fit off by {worst:e} (largest weight {largest:e})"
            );
            group.bench_function(BenchmarkId::new("cmac", format!("blocked-{block}")), |b| {
                b.iter_batched_ref(
                    || start.q_function().weights().to_vec(),
                    |w| blocked_lms(w, &p.inputs, &y, alpha, sweeps, &shared),
                    BatchSize::LargeInput,
                )
            });
        }
        group.finish();
    }
}

/// The shared-feature counts of each block of `block` consecutive rows: `counts[b][j][k]` (k < j,
/// dense, row-major per block) is the number of features that rows k and j of block b share,
/// with multiplicity.
struct Shared {
    block: usize,
    counts: Vec<f64>,
}

impl Shared {
    fn of(inputs: &FeatureMatrix, block: usize) -> Self {
        let n = inputs.n_rows();
        let mut counts = vec![0.0; n.div_ceil(block) * block * block];
        let mut sorted: Vec<Vec<u32>> = vec![Vec::new(); block];
        for (b, rows) in inputs
            .as_slice()
            .chunks(block * inputs.n_grids())
            .enumerate()
        {
            for (s, row) in sorted.iter_mut().zip(rows.chunks_exact(inputs.n_grids())) {
                s.clear();
                s.extend_from_slice(row);
                s.sort_unstable();
            }
            let len = rows.len() / inputs.n_grids();
            for j in 0..len {
                for k in 0..j {
                    counts[(b * block + j) * block + k] = shared(&sorted[j], &sorted[k]) as f64;
                }
            }
        }
        Self { block, counts }
    }
}

/// The number of pairs of equal entries of two ascending lists.
fn shared(a: &[u32], b: &[u32]) -> u32 {
    let (mut i, mut j, mut count) = (0, 0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                let v = a[i];
                let (i0, j0) = (i, j);
                while i < a.len() && a[i] == v {
                    i += 1;
                }
                while j < b.len() && b[j] == v {
                    j += 1;
                }
                count += ((i - i0) * (j - j0)) as u32;
            }
        }
    }
    count
}

/// Rule (2) in blocks (see the module's documentation): `sweeps` passes in collection order.
fn blocked_lms(
    w: &mut [f64],
    inputs: &FeatureMatrix,
    targets: &[f64],
    alpha: f64,
    sweeps: usize,
    shared: &Shared,
) {
    let (m, block) = (inputs.n_grids(), shared.block);
    let mut steps = vec![0.0; block];
    for _ in 0..sweeps {
        let blocks = inputs
            .as_slice()
            .chunks(block * m)
            .zip(targets.chunks(block));
        for (b, (rows, ys)) in blocks.enumerate() {
            for (j, (row, &y)) in rows.chunks_exact(m).zip(ys).enumerate() {
                let c = &shared.counts[(b * block + j) * block..][..j];
                let earlier: f64 = c.iter().zip(&steps).map(|(c, s)| c * s).sum();
                steps[j] = alpha * (y - (rules::sum(w, row) + earlier));
            }
            for (row, &step) in rows.chunks_exact(m).zip(&steps) {
                for &i in row {
                    w[i as usize] += step;
                }
            }
        }
    }
}

fn target_passes(c: &mut Criterion<ThreadCpuTime>) {
    for p in problems() {
        let mut group = c.benchmark_group(format!("targets/{}", p.name));
        group.sample_size(20);
        group.throughput(Throughput::Elements(p.inputs.n_rows() as u64));
        let (l, _) = warmed(&p, &LearnerParams::cmac());
        let q = l.q_function();
        let mut out = vec![0.0; p.inputs.n_rows()];
        let (next, r, t) = (&p.next_bases, &p.rewards, &p.terminal);
        group.bench_function("fast", |b| {
            b.iter(|| q.targets(next, r, t, 0.98, &mut out).unwrap())
        });
        group.bench_function("plain", |b| {
            b.iter(|| rules::targets(q, next, r, t, 0.98, &mut out).unwrap())
        });
        group.bench_function("values-fast", |b| {
            b.iter(|| q.values(&p.inputs, &mut out).unwrap())
        });
        group.bench_function("values-plain", |b| {
            b.iter(|| rules::values(q, &p.inputs, &mut out).unwrap())
        });
        // The passes after a fit in fitted Q iteration: the next targets and the values of the
        // inputs, in one fused pass or as two (the same bits).
        let links = RowLinks::new(&p.inputs, next, p.n_actions).unwrap();
        let mut values = vec![0.0; p.inputs.n_rows()];
        group.bench_function("targets-and-values-fused", |b| {
            b.iter(|| {
                q.targets_and_values(&p.inputs, next, &links, r, t, 0.98, &mut out, &mut values)
                    .unwrap()
            })
        });
        group.bench_function("targets-and-values-separate", |b| {
            b.iter(|| {
                q.targets(next, r, t, 0.98, &mut out).unwrap();
                q.values(&p.inputs, &mut values).unwrap()
            })
        });
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(ThreadCpuTime::new());
    targets = fit_passes, target_passes
}
criterion_main!(benches);
