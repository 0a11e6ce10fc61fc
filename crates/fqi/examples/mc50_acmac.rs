//! One `mc-50` run of the A-CMAC: prints its learning curve (Bellman residual and the greedy
//! policy's test results every 10 iterations).
//!
//! Run with `cargo run --release -p fqi --example mc50_acmac [RUN]`.

// An example program reports on standard output.
#![allow(clippy::print_stdout)]

use fqi::{ExperimentConfig, FqiError, LearnerKind};

fn main() -> Result<(), FqiError> {
    let run: u32 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0);
    let mut experiment = ExperimentConfig::mc_50();
    experiment.learners.retain(|l| l.kind == LearnerKind::ACmac);
    let experiment = experiment.check()?;
    let outcome = fqi::fitted_q_iteration(&experiment.run_configs()[0], run, experiment.id())?;
    let r = &outcome.result;
    println!(
        "mc-50, {}, run {run}: {} episodes, {} transitions, {:.2} s",
        r.learner, r.rounds[0].episodes, r.rounds[0].transitions, r.wall_seconds
    );
    println!("iteration,bellman_residual,success_rate,mean_steps_success,mean_steps_capped");
    for e in &r.evaluations {
        let br = r.iterations[e.n as usize - 1].bellman_residual;
        println!(
            "{},{br:.6e},{:.3},{:.2},{:.2}",
            e.n, e.success_rate, e.mean_steps_success, e.mean_steps_capped
        );
    }
    if let Some(n) = r.diverged_at {
        println!("diverged at iteration {n}");
    }
    Ok(())
}
