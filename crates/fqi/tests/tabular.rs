//! An approximator of the caller's in fitted Q iteration: the tabular example's table, checked
//! against the trait's contract computed by hand, and run by the loop.

use fqi::{ActionValues, Approximator, Cmac, LearnerKind, Transitions};
use fqi_cmac::{Learner, LearnerParams};
use fqi_plants::{MountainCar, MountainCarParams, Plant};
use fqi_tiles::LayoutParams;
use fqi_transitions::{Status, TransitionSet};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::common::{json_without_time, small_mc};

#[allow(dead_code, unreachable_pub)]
#[path = "../examples/tabular.rs"]
mod example;

use example::Table;

fn plant() -> MountainCar {
    MountainCar::new(MountainCarParams::paper()).unwrap()
}

/// The table with `cells` per dimension over the mountain car's box x ∈ [−2, 2], ẋ ∈ [−5, 5].
fn table(cells: usize) -> Table {
    let plant = plant();
    Table {
        state_box: plant.state_box().to_vec(),
        cells,
        values: vec![0.0; cells * cells * plant.n_actions()],
    }
}

/// Three transitions in two cells of a 2 × 2 table: A = (x < 0, ẋ < 0) and B = (x ≥ 0, ẋ ≥ 0).
fn hand_made() -> Transitions {
    let mut set = TransitionSet::new(2, 2).unwrap();
    let continuing = Status::Continuing;
    set.push(&[-0.5, -1.0], 0, -1.0, &[0.5, 1.0], continuing)
        .unwrap();
    set.push(&[-0.6, -1.5], 0, -1.0, &[-0.5, -1.0], continuing)
        .unwrap();
    set.push(&[0.5, 1.0], 1, 0.0, &[1.5, 2.0], Status::Goal)
        .unwrap();
    Transitions::encoded(set, &table(2)).unwrap()
}

#[test]
fn targets_values_and_greedy_actions_follow_the_contract_by_hand() {
    let data = hand_made();
    let mut q = table(2);
    assert_eq!(data.terminal(), [false, false, true]);
    // A fit sets (A, 0) to the mean of −2 and −4, (B, 1) to 6.
    assert!(q.fit(&data, &[-2.0, -4.0, 6.0]).unwrap());
    let mut values = [0.0; 3];
    q.values(&data, &mut values).unwrap();
    assert_eq!(values, [-3.0, -3.0, 6.0]);
    // y = r + γ max_u Q̂(s′, u), y = r when terminal, with γ = 0.5: s′₀ in B (max 6), s′₁ in A
    // (values −3 and 0, max 0), transition 2 terminal.
    let mut y = [f64::NAN; 3];
    q.targets(&data, 0.5, &mut y).unwrap();
    assert_eq!(y, [-1.0 + 0.5 * 6.0, -1.0 + 0.5 * 0.0, 0.0]);
    let (mut y2, mut v2) = ([0.0; 3], [0.0; 3]);
    q.targets_and_values(&data, 0.5, &mut y2, &mut v2).unwrap();
    assert_eq!((y2, v2), (y, values));
    // Greedy actions: the highest value, ties to the lowest action for evaluation.
    assert_eq!(q.greedy_action(&[-0.5, -1.0]), 1);
    assert_eq!(q.greedy_action(&[0.9, 4.0]), 1);
    assert_eq!(q.greedy_action(&[-1.9, 4.9]), 0);
    // Exploration breaks the tie at random, with one draw; no tie, no draw.
    let picks: Vec<usize> = (0..64u64)
        .map(|seed| q.greedy_action_random_ties(&[-1.9, 4.9], &mut ChaCha8Rng::seed_from_u64(seed)))
        .collect();
    assert!(picks.contains(&0) && picks.contains(&1));
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    assert_eq!(q.greedy_action_random_ties(&[0.9, 4.0], &mut rng), 1);
    assert_eq!(rng, ChaCha8Rng::seed_from_u64(1));
    // A NaN propagates into the max (divergence stays visible) and is never greedy.
    let entry = q.index(&[0.5, 1.0], 0);
    q.values[entry] = f64::NAN;
    assert!(q.max_value(&[0.5, 1.0]).is_nan());
    assert_eq!(q.greedy_action(&[0.5, 1.0]), 1);
    // Warm start: a fit keeps the entries no input falls in; reset is Q̂₀ = 0.
    q.reset();
    assert!(q.values.iter().all(|&v| v == 0.0));
}

/// With γ = 0 every target is the reward, so the table fits the same means in every iteration:
/// BR_1 is the mean of Q̂_1² over F, and BR_N = 0 after.
#[test]
fn fitted_q_iteration_runs_a_table_and_its_residual_is_zero_once_it_fits_exactly() {
    let mut e = small_mc(8, 4, 2, 20, 1, &[LearnerKind::Cmac]);
    e.fqi.discount = 0.0;
    let e = e.check().unwrap();
    let config = &e.run_configs()[0];
    let out = fqi::fitted_q_iteration_on(&plant(), table(10), config, 0, e.id()).unwrap();
    let (f, q) = (&out.transitions, &out.approximator);
    assert_eq!(out.result.rounds[0].transitions as usize, f.len());
    let residuals: Vec<f64> = out
        .result
        .iterations
        .iter()
        .map(|r| r.bellman_residual)
        .collect();
    let mut squares = 0.0;
    for l in 0..f.len() {
        squares += q.value(f.state(l), f.action(l)).powi(2);
    }
    assert!(squares > 0.0);
    assert_eq!(residuals, [squares / f.len() as f64, 0.0, 0.0, 0.0]);
    assert_eq!(out.result.evaluations.len(), 2);
    // With ε = 1 the table explores exactly what the built-in learner does (common random
    // numbers: exploration draws from the run's stream only).
    let cmac = fqi::fitted_q_iteration(config, 0, e.id()).unwrap();
    assert_eq!(cmac.transitions.transition_set(), f.transition_set());
}

/// The built-in CMAC, assembled from `fqi-cmac` parts and run through the generic entry point,
/// gives the bits of `fitted_q_iteration`.
#[test]
fn a_cmac_assembled_by_hand_runs_as_the_built_in_learner() {
    let mut e = small_mc(10, 20, 5, 30, 1, &[LearnerKind::Cmac, LearnerKind::ACmac]);
    e.learners[1].weight_reset = true;
    let e = e.check().unwrap();
    for config in e.run_configs() {
        let layout = LayoutParams::mountain_car().check().unwrap();
        let params = LearnerParams {
            kind: config.config().learner.kind.cmac().unwrap(),
            weight_reset: false,
            ..LearnerParams::cmac()
        };
        let learner = Learner::for_layout(&params.check().unwrap(), &layout).unwrap();
        let cmac = Cmac::new(layout, learner).unwrap();
        let by_hand = fqi::fitted_q_iteration_on(&plant(), cmac, config, 0, e.id()).unwrap();
        let built_in = fqi::fitted_q_iteration(config, 0, e.id()).unwrap();
        assert_eq!(
            json_without_time(&by_hand.result),
            json_without_time(&built_in.result)
        );
        assert_eq!(by_hand.approximator.q_function(), &built_in.q_function);
    }
    // A learner sized for another layout is refused, naming the size.
    let params = LearnerParams::cmac().check().unwrap();
    let acrobot = Learner::for_layout(&params, &LayoutParams::acrobot().check().unwrap()).unwrap();
    let err = Cmac::new(LayoutParams::mountain_car().check().unwrap(), acrobot).unwrap_err();
    assert!(err.to_string().contains("n_features"), "{err}");
}
