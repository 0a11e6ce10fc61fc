//! Fitted Q iteration with each CMAC learner on a one-dimensional walk: the state x ∈ [0, 1],
//! action 0 moves left by 0.1 and action 1 right by 0.1 (plus a little noise), every step costs −1,
//! and reaching x ≥ 1 ends the episode with reward 0. The optimal policy always moves right.
//!
//! The features come from an `fqi-tiles` layout of 4 grids of resolution 10 over [0, 1]; the
//! transition set is encoded once, and every iteration is one target pass and one fit. Run it
//! with `cargo run -p fqi-cmac --example chain_walk`.

// An example talks to its reader.
#![allow(clippy::print_stdout)]

use fqi_cmac::{FeatureMatrix, Learner, LearnerKind, LearnerParams};
use fqi_tiles::{DimensionParams, LayoutParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let layout = LayoutParams::new(4, vec![DimensionParams::bounded(0.0, 1.0, 10)], 2).check()?;
    let bases = |x: f64| {
        let mut b = vec![0; layout.n_grids()];
        layout.encode_base(&[x], &mut b);
        b
    };
    // Collect 2,000 random transitions once.
    let mut rng = ChaCha8Rng::seed_from_u64(2007);
    let (mut inputs, mut next, mut rewards, mut terminal) = (vec![], vec![], vec![], vec![]);
    for _ in 0..2000 {
        let x: f64 = rng.random();
        let action = rng.random_range(0..2);
        let step = if action == 1 { 0.1 } else { -0.1 };
        let x2 = (x + step + 0.01 * (rng.random::<f64>() - 0.5)).max(0.0);
        inputs.extend(bases(x).iter().map(|b| b + action as u32));
        next.extend(bases(x2));
        let goal = x2 >= 1.0;
        rewards.push(if goal { 0.0 } else { -1.0 });
        terminal.push(goal);
    }
    // The features never change between iterations: build the matrices once.
    let inputs = FeatureMatrix::from_vec(inputs, layout.n_grids())?;
    let next = FeatureMatrix::from_vec(next, layout.n_grids())?;

    for kind in [
        LearnerKind::Cmac,
        LearnerKind::ACmac,
        LearnerKind::AeCmac,
        LearnerKind::AeCmacExact,
    ] {
        let params = LearnerParams::paper(kind).check()?;
        let mut learner = Learner::for_layout(&params, &layout)?;
        let mut targets = vec![0.0; rewards.len()];
        for _iteration in 0..60 {
            // y = r for terminal transitions, r + γ max_a Q̂(s′, a) otherwise; then fit.
            learner
                .q_function()
                .targets(&next, &rewards, &terminal, 0.98, &mut targets)?;
            let report = learner.fit(&inputs, &targets)?;
            if !report.finite {
                println!("{kind}: diverged");
                break;
            }
        }
        let q = learner.q_function();
        let policy: String = (0..10)
            .map(|i| {
                if q.greedy_action(&bases(i as f64 / 10.0)) == 1 {
                    '>'
                } else {
                    '<'
                }
            })
            .collect();
        println!(
            "{kind:>12}: V(0) = {:8.3}, greedy actions at x = 0.0, 0.1, …, 0.9: {policy}",
            {
                let mut v = [0.0; 2];
                q.action_values(&bases(0.0), &mut v);
                v[0].max(v[1])
            }
        );
    }
    Ok(())
}
