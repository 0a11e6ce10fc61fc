//! CSV import and export.

use proptest::prelude::*;

use fqi_transitions::{EpisodeEnd, Error, TransitionSet};

use crate::binary::arbitrary_set;
use crate::{assert_identical, error_of, small_set};

const HEADER: &str = "episode,step,s0,s1,action,reward,ns0,ns1,status\n";

/// Reads CSV text and checks the error's message.
#[track_caller]
fn check_rejected(text: &str, message: &str) {
    let e = error_of(TransitionSet::read_csv(text.as_bytes()));
    assert_eq!(e.to_string(), message);
}

#[test]
fn export_has_the_specified_columns() {
    let set = small_set();
    let text = set.to_csv_string().unwrap();
    assert!(text.starts_with(HEADER), "the column row comes first");
    assert!(!text.contains('#'), "no metadata in the CSV itself");
    let data: Vec<&str> = text.lines().collect();
    assert_eq!(data[1], "0,0,-0.5,0,2,-1,-0.49,-0,continuing");
    assert_eq!(data[2], "0,1,-0.49,-0,2,0,0.5,0.02,goal");
    assert_eq!(data[4], "2,0,0.3,0.1,1,-1,0.31,0.1,continuing");
    assert_eq!(data.len(), 6);
    let meta = set.csv_meta_string();
    assert!(meta.starts_with("# fqi-transitions csv\t1\n"));
    assert!(meta.contains("# plant\tmountain-car\n"));
    assert!(meta.contains("# plant_param\tdt\t0.05\n"));
    assert!(meta.contains("# metadata\tnote\ttab\\there, newline\\nthere, \\\\ too\n"));
    assert!(meta.contains("# last_episode\topen\n"));
}

/// A plain CSV reader (the `csv` crate's defaults: headers on, no comment character) gets the
/// columns from the first line and every row with as many fields.
#[test]
fn a_default_csv_reader_gets_the_columns() {
    let set = small_set();
    let text = set.to_csv_string().unwrap();
    let mut reader = ::csv::Reader::from_reader(text.as_bytes());
    let columns: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    assert_eq!(
        columns,
        [
            "episode", "step", "s0", "s1", "action", "reward", "ns0", "ns1", "status"
        ]
    );
    let rows: Vec<::csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), set.len());
    assert_eq!(&rows[1][5], "0", "the reward of the goal step");
    assert_eq!(&rows[1][8], "goal");
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), columns.len());
        assert_eq!(row[4].parse::<u32>().unwrap(), set.actions()[i]);
        assert_eq!(
            row[2].parse::<f64>().unwrap().to_bits(),
            set.state(i)[0].to_bits()
        );
    }
}

#[test]
fn small_set_round_trips_bit_exactly() {
    let set = small_set();
    let back =
        TransitionSet::parse_csv_with_meta(&set.to_csv_string().unwrap(), &set.csv_meta_string())
            .unwrap();
    assert_identical(&set, &back);
    assert_eq!(back.to_bytes().unwrap(), set.to_bytes().unwrap());
}

/// `.fqt → .csv (+ sidecar) → .fqt` gives back the same bytes, through files.
#[test]
fn fqt_to_csv_to_fqt_is_byte_identical() {
    let dir = std::env::temp_dir().join(format!("fqi-transitions-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let set = small_set();
    set.save(dir.join("a.fqt")).unwrap();
    let loaded = TransitionSet::load(dir.join("a.fqt")).unwrap();
    loaded.save_csv(dir.join("a.csv")).unwrap();
    assert_eq!(
        fqi_transitions::csv_meta_path(&dir.join("a.csv")),
        dir.join("a.csv.meta")
    );
    assert!(dir.join("a.csv.meta").exists());
    TransitionSet::load_csv(dir.join("a.csv"))
        .unwrap()
        .save(dir.join("b.fqt"))
        .unwrap();
    assert_eq!(
        std::fs::read(dir.join("a.fqt")).unwrap(),
        std::fs::read(dir.join("b.fqt")).unwrap()
    );
    // Without its sidecar the CSV still loads, with the defaults.
    std::fs::remove_file(dir.join("a.csv.meta")).unwrap();
    let bare = TransitionSet::load_csv(dir.join("a.csv")).unwrap();
    assert_eq!(bare.plant(), "");
    assert_eq!(bare.len(), set.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The older layout, the metadata lines before the column row of the CSV, still imports
/// completely, from text and from a file without a sidecar.
#[test]
fn the_older_layout_still_imports() {
    let set = small_set();
    let old = format!("{}{}", set.csv_meta_string(), set.to_csv_string().unwrap());
    assert!(old.starts_with("# fqi-transitions csv\t1\n"));
    assert_identical(&TransitionSet::parse_csv(&old).unwrap(), &set);
    let dir = std::env::temp_dir().join(format!("fqi-transitions-old-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("old.csv"), &old).unwrap();
    let loaded = TransitionSet::load_csv(dir.join("old.csv")).unwrap();
    assert_identical(&loaded, &set);
    assert_eq!(loaded.to_bytes().unwrap(), set.to_bytes().unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An error in the sidecar names the sidecar's line and the column `metadata`.
#[test]
fn a_bad_sidecar_names_its_line() {
    let e = error_of(TransitionSet::parse_csv_with_meta(
        HEADER,
        "# fqi-transitions csv\t1\n# n_actions\tmany\n",
    ));
    assert_eq!(
        e.to_string(),
        "csv error at line 2, column metadata: n_actions should be a positive integer, but is `many`"
    );
}

#[test]
fn a_plain_csv_without_header_lines_is_read() {
    let text = format!(
        "{HEADER}0,0,1,2,4,-1,1.5,2.5,continuing\n0,1,1.5,2.5,0,0,3,3,goal\n1,0,0,0,1,-1,0,0,continuing\n"
    );
    let set = TransitionSet::read_csv(text.as_bytes()).unwrap();
    assert_eq!(set.n_actions(), 5, "the largest action plus one");
    assert_eq!(set.plant(), "");
    assert_eq!(set.episodes().len(), 2);
    assert_eq!(set.episodes()[0].end, EpisodeEnd::Terminated);
    assert_eq!(set.episodes()[1].end, EpisodeEnd::Truncated);
    assert_eq!(set.next_state(0), &[1.5, 2.5]);
}

/// A value the set refuses is told by the file's line, as a parse error is.
#[test]
fn a_nan_names_its_line_and_column() {
    let text = format!("{HEADER}0,0,1,2,0,-1,1,2,continuing\n0,1,1,2,0,-1,1,NaN,continuing\n");
    let e = error_of(TransitionSet::read_csv(text.as_bytes()));
    assert!(
        matches!(e, Error::Csv { line: 3, ref column, .. } if column == "ns1"),
        "{e}"
    );
    check_rejected(
        &format!("{HEADER}0,0,1,2,0,inf,1,2,continuing\n"),
        "csv error at line 2, column reward: every value should be finite, but this one is inf",
    );
    check_rejected(
        &format!("# n_actions\t2\n{HEADER}0,0,-inf,2,0,-1,1,2,continuing\n"),
        "csv error at line 3, column s0: every value should be finite, but this one is -inf",
    );
    // The same line numbering as the parse errors of the same file.
    check_rejected(
        &format!(
            "# n_actions\t2\n{HEADER}0,0,1,2,0,-1,1,2,continuing\n0,1,1,x,0,-1,1,2,continuing\n"
        ),
        "csv error at line 4, column s1: s1 should be a number, but is `x`",
    );
    check_rejected(
        &format!(
            "# n_actions\t2\n{HEADER}0,0,1,2,0,-1,1,2,continuing\n0,1,1,2,0,-1,1,NaN,continuing\n"
        ),
        "csv error at line 4, column ns1: every value should be finite, but this one is NaN",
    );
}

#[test]
fn malformed_csv_names_line_and_column() {
    check_rejected(
        &format!("{HEADER}0,0,1,x,0,-1,1,2,continuing\n"),
        "csv error at line 2, column s1: s1 should be a number, but is `x`",
    );
    check_rejected(
        &format!("# n_actions\t2\n{HEADER}0,0,1,2,0,-1,1,2,continuing\n0,1,1,2,0,-1,1,2,stuck\n"),
        "csv error at line 4, column status: status should be continuing, goal or failure, but is `stuck`",
    );
    check_rejected(
        &format!("{HEADER}0,0,1,2,-1,-1,1,2,continuing\n"),
        "csv error at line 2, column action: action should be an action index (a non-negative 32-bit integer), but is `-1`",
    );
    check_rejected(
        &format!("# n_actions\t2\n{HEADER}0,0,1,2,2,-1,1,2,continuing\n"),
        "csv error at line 3, column action: action should be in [0, 2), but is 2",
    );
    check_rejected(
        &format!("{HEADER}0,1,1,2,0,-1,1,2,continuing\n"),
        "csv error at line 2, column episode: the first row should be episode 0, step 0, but is episode 0, step 1",
    );
    check_rejected(
        &format!("{HEADER}0,0,1,2,0,-1,1,2,continuing\n0,2,1,2,0,-1,1,2,continuing\n"),
        "csv error at line 3, column step: step should be 1, but is 2",
    );
    check_rejected(
        &format!("{HEADER}0,0,1,2,0,0,1,2,goal\n0,1,1,2,0,-1,1,2,continuing\n"),
        "csv error at line 3, column episode: episode 0 goes on after a terminal status",
    );
    check_rejected(
        &format!("{HEADER}0,0,1,2,0,0,1,2,continuing\n2,0,1,2,0,-1,1,2,continuing\n"),
        "csv error at line 3, column episode: episode should be 0 or 1, but is 2",
    );
    let e = error_of(TransitionSet::read_csv(
        format!("{HEADER}0,0,1,2\n").as_bytes(),
    ));
    assert!(matches!(e, Error::Csv { line: 2, .. }), "{e}");
    check_rejected(
        "episode,step,s0,s1,action,reward,ns0,ns1,state\n",
        "csv header should be `episode,step,s0,s1,action,reward,ns0,ns1,status`, but is \
         `episode,step,s0,s1,action,reward,ns0,ns1,state`",
    );
    check_rejected(
        "",
        "csv header should be `episode,step,s0..s{d-1},action,reward,ns0..ns{d-1},status`, but is ``",
    );
    check_rejected(
        &format!("# n_actions\tmany\n{HEADER}"),
        "csv error at line 1, column -: n_actions should be a positive integer, but is `many`",
    );
    check_rejected(
        &format!("# metadata\tk\tbad \\q escape\n{HEADER}"),
        "csv error at line 1, column -: an escape should be one of \\\\ \\t \\n \\r, but is \\q",
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_sets_round_trip_bit_exactly(set in arbitrary_set()) {
        let text = set.to_csv_string().unwrap();
        prop_assert!(text.starts_with("episode,step,"));
        let back = TransitionSet::parse_csv_with_meta(&text, &set.csv_meta_string()).unwrap();
        assert_identical(&set, &back);
        prop_assert_eq!(back.to_bytes().unwrap(), set.to_bytes().unwrap());
    }
}
