//! Divergence (SPEC §5): recorded, never a panic; the remaining evaluation points are diverged.

use fqi::LearnerKind;

use crate::common::small_mc;

#[test]
fn exploding_cmac_is_recorded() {
    // An LMS CMAC with α = 1 moves each of the 10 active weights by the whole error: every
    // update overshoots tenfold, and the weights overflow within a few iterations.
    let mut e = small_mc(10, 100, 20, 30, 1, &[LearnerKind::Cmac]);
    e.learners[0].alpha = 1.0;
    let e = e.check().unwrap();
    let r = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id())
        .unwrap()
        .result;
    let at = r.diverged_at.expect("the run should diverge") as usize;
    assert!((1..100).contains(&at), "{at}");
    assert_eq!(r.iterations.len(), at);
    assert!(r.iterations[at - 1].bellman_residual.is_nan());
    assert!(
        r.iterations[..at - 1]
            .iter()
            .all(|i| i.bellman_residual.is_finite())
    );
    // Every evaluation point (20, 40, …, 100) is reported; those at or after the divergence
    // have no success and every episode at the limit.
    let points: Vec<u32> = r.evaluations.iter().map(|e| e.n).collect();
    assert_eq!(points, [20, 40, 60, 80, 100]);
    for ev in r.evaluations.iter().filter(|ev| ev.n as usize >= at) {
        assert_eq!(ev.success_rate, 0.0);
        assert!(ev.mean_steps_success.is_nan());
        assert_eq!(ev.mean_steps_capped, 300.0);
    }
    let json: serde_json::Value = serde_json::to_value(&r).unwrap();
    assert!(json["iterations"][at - 1]["bellman_residual"].is_null());
    assert_eq!(json["diverged_at"], at);
}

#[test]
fn eval_points_with_a_ragged_end() {
    // 2 rounds × 15 iterations, evaluation every 20: points 20 and 30 (the last iteration).
    let mut e = small_mc(5, 15, 20, 10, 1, &[LearnerKind::ACmac]);
    e.fqi.rounds = 2;
    let e = e.check().unwrap();
    let r = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id())
        .unwrap()
        .result;
    let points: Vec<u32> = r.evaluations.iter().map(|e| e.n).collect();
    assert_eq!(points, [20, 30]);
    assert_eq!(r.iterations.len(), 30);
    assert_eq!(r.rounds.len(), 2);
    assert_eq!((r.rounds[0].episodes, r.rounds[1].episodes), (5, 10));
    assert!(r.rounds[1].transitions > r.rounds[0].transitions);
}
