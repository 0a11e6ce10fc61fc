//! Divergence (model.md §5, §9 R5): recorded, never a panic; the remaining evaluation points are
//! diverged; the result serialises with nulls and parses back; non-finite values in an offline
//! transition file are a typed error at load.

use fqi::{FqiError, LearnerKind, RunResult};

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
    // Every non-finite number of the result is a null in its JSON, and nothing else is: the
    // diverged residual and the mean steps of each evaluation without a success (over all
    // starts and over the starts that are not goal states).
    let nulls = count_nulls(&json);
    let no_success = r
        .evaluations
        .iter()
        .filter(|ev| ev.mean_steps_success.is_nan())
        .count();
    let no_success_non_goal = r
        .evaluations
        .iter()
        .filter(|ev| ev.mean_steps_success_non_goal.is_nan())
        .count();
    assert!(no_success >= 1);
    assert_eq!(nulls, 1 + no_success + no_success_non_goal, "{json}");
    // The JSON text parses back to the same result: the nulls read back as NaN, and printing it
    // again gives the same bytes.
    let text = serde_json::to_string_pretty(&r).unwrap();
    let back: RunResult = serde_json::from_str(&text).unwrap();
    assert_eq!(back.diverged_at, r.diverged_at);
    assert!(back.iterations[at - 1].bellman_residual.is_nan());
    assert_eq!(back.iterations[..at - 1], r.iterations[..at - 1]);
    assert_eq!(back.config, r.config);
    assert_eq!(serde_json::to_string_pretty(&back).unwrap(), text);
}

/// The number of JSON nulls in `v`, at any depth.
fn count_nulls(v: &serde_json::Value) -> usize {
    match v {
        serde_json::Value::Null => 1,
        serde_json::Value::Array(a) => a.iter().map(count_nulls).sum(),
        serde_json::Value::Object(o) => o.values().map(count_nulls).sum(),
        _ => 0,
    }
}

#[test]
fn a_diverging_configuration_from_toml_runs_to_the_end() {
    // The user's path: the printed `mc-50` preset, scaled down, with the LMS CMAC at α = 1 and
    // per-weight steps (the preset's), parsed and checked as `run --config` does.
    let text = fqi::ExperimentConfig::mc_50().to_toml().unwrap();
    let text = text
        .replace("episodes_per_round = 50", "episodes_per_round = 8")
        .replace("iterations_per_round = 500", "iterations_per_round = 60")
        .replace("n_eval_episodes = 1000", "n_eval_episodes = 20")
        .replacen("alpha = 0.01", "alpha = 1.0", 1);
    let cut = text.find("[[learners]]\nkind = \"acmac\"").unwrap();
    let e = fqi::ExperimentConfig::from_toml(&text[..cut])
        .unwrap()
        .check()
        .unwrap();
    let rc = &e.run_configs()[0];
    assert_eq!(rc.config().learner.kind, LearnerKind::Cmac);
    assert_eq!(rc.config().learner.lms_step, fqi::LmsStep::PerWeight);
    let r = fqi::fitted_q_iteration(rc, 0, e.id()).unwrap().result;
    let at = r
        .diverged_at
        .expect("α = 1 should make the weights overflow");
    assert!((1..60).contains(&at), "{at}");
    // The run went to the end: every evaluation point (10, 20, …, 60) is reported.
    let points: Vec<u32> = r.evaluations.iter().map(|e| e.n).collect();
    assert_eq!(points, [10, 20, 30, 40, 50, 60]);
    assert_eq!(r.rounds.len(), 1);
    let text = serde_json::to_string(&r).unwrap();
    let back: RunResult = serde_json::from_str(&text).unwrap();
    assert_eq!(back.diverged_at, Some(at));
    assert_eq!(serde_json::to_string(&back).unwrap(), text);
}

/// CRC-32 (IEEE, reflected, polynomial 0xEDB88320), bit by bit: the `.fqt` checksum.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// `bytes` with `patch` written at `offset` and the checksum rewritten, so that only the
/// loader's validation behind the checksum can catch it.
fn forge(bytes: &[u8], offset: usize, patch: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    out[offset..offset + patch.len()].copy_from_slice(patch);
    let body = out.len() - 4;
    let crc = crc32(&out[..body]);
    out[body..].copy_from_slice(&crc.to_le_bytes());
    out
}

#[test]
fn non_finite_values_in_an_offline_file_are_a_typed_error_at_the_check() {
    let e = small_mc(4, 1, 1, 0, 1, &[LearnerKind::ACmac])
        .check()
        .unwrap();
    let out = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    let set = out.transitions.transition_set();
    let n = set.len();
    assert!(n > 2, "{n}");
    let bytes = set.to_bytes().unwrap();
    // The checksum helper agrees with the writer's.
    assert_eq!(forge(&bytes, 0, &bytes[..1]), bytes);
    // The payload (model.md §2 `.fqt`): n states of dimension 2, n u32 actions, n f64 rewards, n next
    // states, ...; it starts after the 28-byte preamble and the header.
    let header = u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize;
    let at = 28 + header;
    let rewards = at + 16 * n + 4 * n;
    let next_states = rewards + 8 * n;
    let dir = std::env::temp_dir();
    let last = format!("row {}, column ns1", n - 1);
    for (i, (offset, value, expected)) in [
        (at, f64::NAN, "row 0, column s0"),
        (rewards + 8, f64::INFINITY, "row 1, column reward"),
        (
            next_states + 16 * (n - 1) + 8,
            f64::NEG_INFINITY,
            last.as_str(),
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let path = dir.join(format!("fqi-nonfinite-{}-{i}.fqt", std::process::id()));
        std::fs::write(&path, forge(&bytes, offset, &value.to_le_bytes())).unwrap();
        let mut offline = small_mc(0, 5, 5, 0, 1, &[LearnerKind::ACmac]);
        offline.transitions = Some(path.clone());
        // The check reads the file, so the error comes before any run starts.
        let err = offline.check().unwrap_err();
        let _ = std::fs::remove_file(&path);
        assert!(matches!(err, FqiError::TransitionFile { .. }), "{err:?}");
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
        let message = err.to_string();
        for part in ["non-finite value", expected, &format!("is {value}")] {
            assert!(
                message.contains(part),
                "`{message}` should contain `{part}`"
            );
        }
    }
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
