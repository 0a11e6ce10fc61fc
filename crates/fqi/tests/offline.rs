//! Offline mode (SPEC §7): FQI on a fixed transition set read from a file.

use fqi::LearnerKind;

use crate::common::small_mc;

#[test]
fn a_saved_set_replays_the_run() {
    let e = small_mc(15, 40, 20, 50, 1, &[LearnerKind::ACmac])
        .check()
        .unwrap();
    let online = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    let path = std::env::temp_dir().join(format!("fqi-offline-{}.fqt", std::process::id()));
    online.transitions.transition_set().save(&path).unwrap();

    // The same run configuration with the file and no exploration: the same iterations on the
    // same F give the same bits.
    let mut offline = small_mc(0, 40, 20, 50, 1, &[LearnerKind::ACmac]);
    offline.transitions = Some(path.clone());
    let offline = offline.check().unwrap();
    let replay = fqi::fitted_q_iteration(&offline.run_configs()[0], 0, e.id()).unwrap();
    let _ = std::fs::remove_file(&path);
    let (a, b) = (&online.result, &replay.result);
    assert_eq!(
        serde_json::to_string(&a.iterations).unwrap(),
        serde_json::to_string(&b.iterations).unwrap()
    );
    assert_eq!(
        serde_json::to_string(&a.evaluations).unwrap(),
        serde_json::to_string(&b.evaluations).unwrap()
    );
    assert_eq!(a.rounds[0].transitions, b.rounds[0].transitions);
    // No mountain-car start is a goal state, so the file holds every episode.
    assert_eq!(a.rounds[0].episodes, b.rounds[0].episodes);
    assert_eq!(online.q_function, replay.q_function);
}

#[test]
fn a_file_of_another_plant_is_refused() {
    let e = small_mc(3, 1, 1, 0, 1, &[LearnerKind::ACmac])
        .check()
        .unwrap();
    let out = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    let path = std::env::temp_dir().join(format!("fqi-offline-mc-{}.fqt", std::process::id()));
    out.transitions.transition_set().save(&path).unwrap();
    let mut acrobot = fqi::ExperimentConfig::acrobot();
    acrobot.fqi.episodes_per_round = 0;
    acrobot.transitions = Some(path.clone());
    let acrobot = acrobot.check().unwrap();
    let err = fqi::fitted_q_iteration(&acrobot.run_configs()[0], 0, "x").unwrap_err();
    let _ = std::fs::remove_file(&path);
    let message = err.to_string();
    assert!(
        message.contains("mountain-car") && message.contains("acrobot"),
        "{message}"
    );
    // A missing file is the loader's typed error, not a panic.
    let mut missing = fqi::ExperimentConfig::mc_50();
    missing.fqi.episodes_per_round = 0;
    missing.transitions = Some("/nonexistent/f.fqt".into());
    let missing = missing.check().unwrap();
    let err = fqi::fitted_q_iteration(&missing.run_configs()[0], 0, "x").unwrap_err();
    assert!(err.to_string().contains("/nonexistent/f.fqt"), "{err}");
}
