//! End to end on a reduced `mc-50`: 50 random episodes, 500 iterations, 2 runs of the averagers.

use fqi::LearnerKind;

use crate::common::small_mc;

#[test]
fn averagers_converge_and_acmac_reaches_the_goal() {
    // Measured (runs 0–3 of this configuration, 300 test episodes): the A-CMAC's and the
    // exact-mean CMAC's residuals fall to 1e-17…1e-24 by iteration 300 and to 0…1e-28 by 500;
    // the AE-CMAC's falls slowly and steadily, 4.5e-4…5.5e-4 at iteration 10, 6.3e-5…7.1e-5 at
    // 500. The A-CMAC's greedy policy reaches the goal from 97–100 % of the test starts in
    // 17.6–18.9 steps (the optimum averages 16.9), stable from iteration 100 on.
    let e = small_mc(
        50,
        500,
        250,
        300,
        2,
        &[
            LearnerKind::ACmac,
            LearnerKind::AeCmac,
            LearnerKind::AeCmacExact,
        ],
    )
    .check()
    .unwrap();
    let results = fqi::run_experiment(&e).unwrap();
    assert_eq!(results.len(), 6);
    for r in &results {
        assert_eq!(r.diverged_at, None);
        let transitions = r.rounds[0].transitions;
        // The paper: about 6,200 transitions for 50 episodes (measured 5,629–6,212).
        assert!((4000..8000).contains(&transitions), "{transitions}");
        let br = |n: usize| r.iterations[n - 1].bellman_residual;
        match r.learner.as_str() {
            "acmac" | "aecmac-exact" => {
                assert!(
                    br(300) < 1e-12,
                    "{} run {}: {:e}",
                    r.learner,
                    r.run,
                    br(300)
                );
                assert!(
                    br(500) < 1e-20,
                    "{} run {}: {:e}",
                    r.learner,
                    r.run,
                    br(500)
                );
            }
            _ => {
                assert!(br(500) < 5e-4, "aecmac run {}: {:e}", r.run, br(500));
                assert!(
                    br(500) < br(300) && br(300) < br(100),
                    "aecmac run {}",
                    r.run
                );
            }
        }
        if r.learner == "acmac" {
            let last = r.evaluations.last().unwrap();
            assert_eq!(last.n, 500);
            assert!(
                last.success_rate >= 0.9,
                "run {}: {}",
                r.run,
                last.success_rate
            );
            assert!(
                last.mean_steps_success > 16.0 && last.mean_steps_success < 25.0,
                "run {}: {}",
                r.run,
                last.mean_steps_success
            );
        }
    }
}
