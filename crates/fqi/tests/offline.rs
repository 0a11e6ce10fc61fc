//! Offline mode (model.md §7): FQI on a fixed transition set read from a file.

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
fn a_file_of_another_plant_is_refused_by_the_check() {
    let e = small_mc(3, 1, 1, 0, 1, &[LearnerKind::ACmac])
        .check()
        .unwrap();
    let out = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    let path = std::env::temp_dir().join(format!("fqi-offline-mc-{}.fqt", std::process::id()));
    out.transitions.transition_set().save(&path).unwrap();
    let mut acrobot = fqi::ExperimentConfig::acrobot();
    acrobot.fqi.episodes_per_round = 0;
    acrobot.transitions = Some(path.clone());
    // The check reads the file: a wrong plant is an error before any run starts.
    let err = acrobot.check().unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("mountain-car") && message.contains("acrobot"),
        "{message}"
    );
    // A file without a plant name but with the wrong state dimension is refused too.
    let mut unnamed = out.transitions.transition_set().clone();
    unnamed.set_plant("", Default::default()).unwrap();
    unnamed.save(&path).unwrap();
    let mut acrobot = fqi::ExperimentConfig::acrobot();
    acrobot.fqi.episodes_per_round = 0;
    acrobot.transitions = Some(path.clone());
    let err = acrobot.check().unwrap_err().to_string();
    assert!(
        err.contains("should have 4 values") && err.contains("have 2"),
        "{err}"
    );
    let _ = std::fs::remove_file(&path);
    // A missing file is the loader's typed error, naming the file, not a panic.
    let mut missing = fqi::ExperimentConfig::mc_50();
    missing.fqi.episodes_per_round = 0;
    missing.transitions = Some("/nonexistent/f.fqt".into());
    let err = missing.check().unwrap_err();
    assert!(err.to_string().contains("/nonexistent/f.fqt"), "{err}");
}

/// A CSV file (the format of `transitions convert`) is read like the `.fqt` it converts to: the
/// same run, the same checksum; a relative path is resolved against the folder given to the
/// check; the checksum of a `.fqt` file is the one its last four bytes hold.
#[test]
fn a_csv_file_and_a_relative_path_are_accepted() {
    let e = small_mc(6, 1, 1, 0, 1, &[LearnerKind::ACmac])
        .check()
        .unwrap();
    let out = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    let dir = std::env::temp_dir().join(format!("fqi-offline-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let set = out.transitions.transition_set();
    set.save(dir.join("f.fqt")).unwrap();
    set.save_csv(dir.join("f.CSV")).unwrap();
    let bytes = std::fs::read(dir.join("f.fqt")).unwrap();
    let stored = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap());
    let run = |file: &str| {
        let mut c = small_mc(0, 4, 5, 0, 1, &[LearnerKind::ACmac]);
        c.transitions = Some(file.into());
        let c = c.check_in(&dir).unwrap();
        let rc = &c.run_configs()[0];
        assert_eq!(rc.transitions_crc32(), Some(stored), "{file}");
        assert_eq!(rc.transitions_path(), Some(dir.join(file).as_path()));
        let r = fqi::fitted_q_iteration(rc, 0, "x").unwrap().result;
        assert_eq!(r.transitions_crc32, Some(format!("{stored:08x}")));
        assert_eq!(r.config_hash, rc.config_hash(0));
        assert_eq!(r.config.transitions, Some(file.into()));
        r
    };
    let (fqt, csv) = (run("f.fqt"), run("f.CSV"));
    assert_eq!(
        serde_json::to_string(&fqt.iterations).unwrap(),
        serde_json::to_string(&csv.iterations).unwrap()
    );
    assert_eq!(fqt.rounds, csv.rounds);
    // Relative to the current directory (the crate's, which holds no such file), the same name
    // is another, missing, file.
    let mut c = small_mc(0, 4, 5, 0, 1, &[LearnerKind::ACmac]);
    c.transitions = Some("f.fqt".into());
    assert!(c.check().is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Another file at the same path gives another hash: results never outlive the transitions they
/// were computed on.
#[test]
fn the_hash_follows_the_file_contents() {
    let dir = std::env::temp_dir().join(format!("fqi-offline-hash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mine.fqt");
    let mut hashes = Vec::new();
    for episodes in [3, 4] {
        let e = small_mc(episodes, 1, 1, 0, 1, &[LearnerKind::ACmac])
            .check()
            .unwrap();
        let out = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
        out.transitions.transition_set().save(&path).unwrap();
        let mut c = small_mc(0, 4, 5, 0, 1, &[LearnerKind::ACmac]);
        c.transitions = Some(path.clone());
        let c = c.check().unwrap();
        hashes.push(c.run_configs()[0].config_hash(0));
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert_ne!(hashes[0], hashes[1]);
}

/// The loop's residuals and last Q̂ against a plain loop written here: per iteration the target
/// pass, the fit and the value pass, each separate (the targets and values from the plain loops
/// of `fqi_cmac::rules`), over two rounds of a fixed F. The loop computes the values and the
/// next targets in one fused pass; the bits must be those of the separate passes.
#[test]
fn the_loop_equals_separate_passes_bit_for_bit() {
    let e = small_mc(12, 1, 1, 0, 1, &[LearnerKind::ACmac])
        .check()
        .unwrap();
    let online = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    let path = std::env::temp_dir().join(format!("fqi-separate-{}.fqt", std::process::id()));
    online.transitions.transition_set().save(&path).unwrap();
    let (rounds, iterations) = (2usize, 15usize);
    // Resolution 10: 19 KiB of weights (the loop runs two passes); 50: 0.4 MiB (one fused pass).
    for (kind, reset, alpha, resolution) in [
        (LearnerKind::Cmac, false, 0.01, 10),
        (LearnerKind::Cmac, false, 0.01, 50),
        (LearnerKind::Cmac, true, 0.01, 50),
        (LearnerKind::ACmac, false, 0.3, 50),
        (LearnerKind::AeCmac, false, 0.01, 50),
        (LearnerKind::AeCmac, false, 0.01, 10),
    ] {
        let mut c = small_mc(0, iterations as i64, 5, 0, 1, &[kind]);
        c.tiles.resolution = resolution;
        c.fqi.rounds = rounds as i64;
        c.learners[0].weight_reset = reset;
        c.learners[0].alpha = alpha;
        c.transitions = Some(path.clone());
        let c = c.check().unwrap();
        let rc = &c.run_configs()[0];
        let run = fqi::fitted_q_iteration(rc, 0, c.id()).unwrap();
        assert_eq!(run.result.diverged_at, None);
        // F as the run encoded it with its layout (no exploration: the file's transitions).
        let f = &run.transitions;
        assert_eq!(f.len(), online.transitions.len());
        let fused = run.layout.n_features() * 8 > 256 << 10;
        assert_eq!(fused, resolution == 50);

        let params = fqi_cmac::LearnerParams {
            kind: kind.cmac().unwrap(),
            alpha,
            n_duplicates: rc.counts().n_duplicates.get(),
            order: fqi_cmac::Order::Sweeps,
            shuffle_seed: 0,
            lms_step: rc.config().learner.lms_step,
            weight_reset: reset,
        }
        .check()
        .unwrap();
        let layout = &run.layout;
        let mut learner = fqi_cmac::Learner::for_layout(&params, layout).unwrap();
        let n = f.len();
        let (mut pred, mut pred_new, mut y) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut residuals = Vec::new();
        for _ in 0..rounds {
            fqi_cmac::rules::values(learner.q_function(), f.features(), &mut pred).unwrap();
            for _ in 0..iterations {
                let q = learner.q_function();
                let (b, r, t) = (f.next_bases(), f.rewards(), f.terminal());
                fqi_cmac::rules::targets(q, b, r, t, rc.config().fqi.discount, &mut y).unwrap();
                assert!(learner.fit(f.features(), &y).unwrap().finite);
                let q = learner.q_function();
                fqi_cmac::rules::values(q, f.features(), &mut pred_new).unwrap();
                let sum: f64 = pred_new
                    .iter()
                    .zip(&pred)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum();
                residuals.push((sum / n as f64).to_bits());
                std::mem::swap(&mut pred, &mut pred_new);
            }
        }
        let got: Vec<u64> = run
            .result
            .iterations
            .iter()
            .map(|i| i.bellman_residual.to_bits())
            .collect();
        assert_eq!(got, residuals, "{kind:?}, reset {reset}");
        assert_eq!(
            &run.q_function,
            learner.q_function(),
            "{kind:?}, reset {reset}"
        );
    }
    let _ = std::fs::remove_file(&path);
}

/// Encoding a whole set at once (offline mode: several chunks of rows) gives every row's
/// features as the layout encodes that row, and the same matrices as the exploration, which
/// encodes each round's new transitions as they come.
#[test]
fn encoding_a_set_at_once_equals_encoding_each_row() {
    // Two rounds: the second round's rows are appended to the first's.
    let mut e = small_mc(25, 2, 2, 0, 1, &[LearnerKind::ACmac]);
    e.fqi.rounds = 2;
    let e = e.check().unwrap();
    let online = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    assert_eq!(online.result.rounds.len(), 2);
    let layout = &online.layout;
    let set = online.transitions.transition_set().clone();
    // More rows than one chunk of the encoder, and not a multiple of it.
    assert!(
        set.len() > 2 * 1024 && !set.len().is_multiple_of(1024),
        "{}",
        set.len()
    );
    let offline = fqi::EncodedTransitions::from_set(set.clone(), layout).unwrap();
    let m = layout.n_grids();
    assert_eq!(offline.features().n_rows(), set.len());
    assert_eq!(offline.next_bases().n_rows(), set.len());
    let (mut features, mut bases) = (vec![0u32; m], vec![0u32; m]);
    for l in 0..set.len() {
        layout.encode(set.state(l), set.actions()[l] as usize, &mut features);
        layout.encode_base(set.next_state(l), &mut bases);
        assert_eq!(offline.features().row(l), features.as_slice(), "row {l}");
        assert_eq!(offline.next_bases().row(l), bases.as_slice(), "row {l}");
    }
    assert_eq!(
        offline.features().as_slice(),
        online.transitions.features().as_slice()
    );
    assert_eq!(
        offline.next_bases().as_slice(),
        online.transitions.next_bases().as_slice()
    );
    assert_eq!(
        offline.features().max_index(),
        online.transitions.features().max_index()
    );
}
