//! A plant with a known optimal Q: FQI with the averagers on a layout that gives every state
//! cells of its own converges to it.

use fqi::{
    CustomPlantConfig, ExperimentConfig, LearnerConfig, LearnerKind, Offsets, PlantConfig,
    ValidRunConfig,
};
use fqi_plants::{BoxDimension, Plant, Status, Step};
use nalgebra::SVector;
use rand::Rng;

/// States 0, 1, …, K − 1 on a line; action 0 moves left (staying at 0), action 1 right; K − 1
/// is the goal. Reward −1 per step, 0 on reaching the goal (model.md §1.5's scheme without failures).
struct Chain;

const K: usize = 6;
const GAMMA: f64 = 0.9;

impl Plant<1> for Chain {
    fn name(&self) -> &'static str {
        "chain"
    }
    fn state_names(&self) -> [&'static str; 1] {
        ["s"]
    }
    fn action_values(&self) -> &[f64] {
        &[-1.0, 1.0]
    }
    fn step(&self, state: &SVector<f64, 1>, action: usize) -> Step<1> {
        let s = state[0] as usize;
        let next = if action == 0 {
            s.saturating_sub(1)
        } else {
            s + 1
        };
        let goal = next == K - 1;
        Step {
            next_state: SVector::<f64, 1>::new(next as f64),
            reward: if goal { 0.0 } else { -1.0 },
            status: if goal {
                Status::Goal
            } else {
                Status::Continuing
            },
        }
    }
    fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> SVector<f64, 1> {
        SVector::<f64, 1>::new(rng.random_range(0..K - 1) as f64)
    }
    fn is_goal(&self, state: &SVector<f64, 1>) -> bool {
        state[0] as usize == K - 1
    }
    fn state_box(&self) -> [BoxDimension; 1] {
        // Resolution K over [−0.5, K − 0.5]: state s is the centre of cell s in grid 0, and the
        // other grids' shifts (less than a cell) keep distinct states in distinct cells.
        [BoxDimension {
            lo: -0.5,
            hi: K as f64 - 0.5,
            wraps: false,
        }]
    }
}

/// V*(s) = −(1 + γ + … + γ^{d−2}) with d = K − 1 − s steps to the goal (the last step earns 0).
fn v_star(s: usize) -> f64 {
    let d = (K - 1 - s) as i32;
    if d == 0 {
        0.0
    } else {
        -(1.0 - GAMMA.powi(d - 1)) / (1.0 - GAMMA)
    }
}

fn q_star(s: usize, a: usize) -> f64 {
    if a == 1 {
        v_star(s)
    } else {
        -1.0 + GAMMA * v_star(s.saturating_sub(1))
    }
}

fn config(kind: LearnerKind, alpha: f64, iterations: i64) -> ValidRunConfig {
    let mut e = ExperimentConfig::mc_50();
    e.id = "chain".into();
    e.seed.key = "chain".into();
    e.plant = PlantConfig::Custom(CustomPlantConfig {
        label: "chain".into(),
    });
    e.tiles.n_grids = 3;
    e.tiles.resolution = K as i64;
    e.tiles.offsets = Offsets::Uniform;
    e.fqi.discount = GAMMA;
    e.fqi.episodes_per_round = 40;
    e.fqi.max_steps_learn = 30;
    e.fqi.max_steps_test = 20;
    e.fqi.iterations_per_round = iterations;
    e.fqi.eval_every = iterations;
    e.fqi.n_eval_episodes = 50;
    let mut learner = LearnerConfig::paper(kind);
    learner.alpha = alpha;
    e.learners = vec![learner];
    e.check().unwrap().run_configs()[0].clone()
}

#[track_caller]
fn check(kind: LearnerKind, alpha: f64, iterations: i64, tolerance: f64) {
    let config = config(kind, alpha, iterations);
    let cmac = fqi::Cmac::for_run(&config, &Chain, 0).unwrap();
    let out = fqi::fitted_q_iteration_on(&Chain, cmac, &config, 0, "chain").unwrap();
    let (layout, q_function) = (out.approximator.layout(), out.approximator.q_function());
    let mut bases = vec![0u32; layout.n_grids()];
    let mut q = [0.0; 2];
    for s in 0..K - 1 {
        layout.encode_base(&[s as f64], &mut bases);
        q_function.action_values(&bases, &mut q);
        for (a, &value) in q.iter().enumerate() {
            assert!(
                (value - q_star(s, a)).abs() < tolerance,
                "{kind}: Q({s}, {a}) = {value} but Q* = {}",
                q_star(s, a)
            );
        }
    }
    // The greedy policy goes right: every test episode succeeds in K − 1 − s steps.
    let starts = fqi::evaluation_starts(&Chain, 2007, "chain", 50);
    let expected = starts.iter().map(|s| (K - 1) as f64 - s[0]).sum::<f64>() / 50.0;
    let last = out.result.evaluations.last().unwrap();
    assert_eq!(last.success_rate, 1.0);
    assert!((last.mean_steps_success - expected).abs() < 1e-12);
    assert!((last.mean_steps_capped - expected).abs() < 1e-12);
    // The residual has converged too.
    assert!(out.result.iterations.last().unwrap().bellman_residual < tolerance * tolerance);
    assert_eq!(out.result.diverged_at, None);
}

#[test]
fn exact_mean_converges_to_q_star() {
    // Value iteration on a deterministic tabular problem: exact after K iterations, then fixed.
    check(LearnerKind::AeCmacExact, 0.01, 60, 1e-9);
}

#[test]
fn acmac_converges_to_q_star() {
    check(LearnerKind::ACmac, 0.1, 300, 1e-6);
    check(LearnerKind::ACmac, 0.01, 600, 1e-6);
}
