//! Writes the seed corpora of the fuzz targets into `fuzz/seeds/<target>/`: a handful of small,
//! valid files that between them use every feature of the formats (plant parameters, metadata
//! with escapes, goal, failure, truncated and open episodes, negative zero, a subnormal, an empty
//! set, dimensions 1 to 4; Q-functions with every offset kind, hashing, both readouts and
//! non-finite weights).
//!
//! `cargo run --manifest-path fuzz/Cargo.toml --example write_seeds` (from the repository root).

use std::collections::BTreeMap;
use std::error::Error;
use std::fs;
use std::path::Path;

use fqi_cmac::{QFunction, Readout, decode_q_function, encode_q_function};
use fqi_tiles::{DimensionParams, LayoutParams, Offsets};
use fqi_transitions::{Status, TransitionSet};

fn sets() -> Result<Vec<(&'static str, TransitionSet)>, fqi_transitions::Error> {
    let empty = TransitionSet::new(1, 1)?;

    let mut full = TransitionSet::new(2, 3)?;
    let params = BTreeMap::from([("dt".to_owned(), 0.05), ("mass".to_owned(), 1.0)]);
    full.set_plant("mountain-car", params)?;
    full.metadata_mut()
        .insert("seed".to_owned(), "42".to_owned());
    full.metadata_mut().insert(
        "note".to_owned(),
        "tab\there, newline\nthere, \\ too\r".to_owned(),
    );
    full.push(&[-0.5, 0.0], 2, -1.0, &[-0.49, -0.0], Status::Continuing)?;
    full.push(&[-0.49, -0.0], 2, 0.0, &[0.5, 0.02], Status::Goal)?;
    full.push(&[0.1, 5e-324], 0, -1000.0, &[-1.3, 1e300], Status::Failure)?;
    full.push(&[0.3, 0.1], 1, -1.0, &[0.31, 0.1], Status::Continuing)?;
    full.end_episode()?;
    full.push(&[0.7, -0.2], 1, -1.0, &[0.69, -0.21], Status::Continuing)?;

    let mut one_d = TransitionSet::new(1, 2)?;
    one_d.push(&[0.25], 1, 1.5, &[0.75], Status::Goal)?;

    let mut acrobot = TransitionSet::new(4, 3)?;
    acrobot.set_plant("acrobot", BTreeMap::from([("g".to_owned(), 9.8)]))?;
    acrobot.push(
        &[0.0, 0.1, -0.2, 0.3],
        0,
        -1.0,
        &[0.01, 0.1, -0.2, 0.31],
        Status::Continuing,
    )?;
    acrobot.push(
        &[0.01, 0.1, -0.2, 0.31],
        2,
        -1.0,
        &[0.02, 0.11, -0.19, 0.3],
        Status::Continuing,
    )?;
    acrobot.end_episode()?;

    Ok(vec![
        ("empty", empty),
        ("full", full),
        ("one-d", one_d),
        ("acrobot", acrobot),
    ])
}

/// Small Q-function files: every offset kind, hashing, both readouts, a non-finite weight (a
/// diverged LMS CMAC is saved as it is).
fn q_functions() -> Result<Vec<(&'static str, Vec<u8>)>, Box<dyn Error>> {
    let car = vec![
        DimensionParams::bounded(-2.0, 2.0, 2),
        DimensionParams::bounded(-5.0, 5.0, 1),
    ];
    let angle = vec![DimensionParams::wrapping(-3.0, 3.0, 3)];
    let mut random = LayoutParams::new(3, angle.clone(), 2);
    random.offsets = Offsets::Random { seed: 7 };
    let mut explicit = LayoutParams::new(2, car.clone(), 2);
    explicit.offsets = Offsets::Explicit(vec![1, 1]);
    let mut uniform = LayoutParams::new(2, angle, 1);
    uniform.offsets = Offsets::Uniform;
    let mut hashed = LayoutParams::new(2, car.clone(), 2);
    hashed.hash_table_size = Some(10);
    let cases = [
        (
            "displacement-mean",
            LayoutParams::new(2, car, 2),
            Readout::Mean,
        ),
        ("random-sum", random, Readout::Sum),
        ("explicit-mean", explicit, Readout::Mean),
        ("uniform-sum", uniform, Readout::Sum),
        ("hashed-mean", hashed, Readout::Mean),
    ];
    let mut out = Vec::new();
    for (i, (name, params, readout)) in cases.into_iter().enumerate() {
        let layout = params.check()?;
        let mut q = QFunction::new(fqi_cmac::Dims::of(&layout), readout)?;
        for (k, w) in q.weights_mut().iter_mut().enumerate() {
            *w = (k as f64 - 3.0) * 0.25;
        }
        q.weights_mut()[0] = -0.0;
        if i == 1 {
            q.weights_mut()[1] = f64::INFINITY;
            q.weights_mut()[2] = f64::NAN;
        }
        let bytes = encode_q_function(&layout, &q)?;
        let (back_layout, back_q) = decode_q_function(&bytes)?;
        assert_eq!(encode_q_function(&back_layout, &back_q)?, bytes);
        out.push((name, bytes));
    }
    Ok(out)
}

fn main() -> Result<(), Box<dyn Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("seeds");
    let fqt = root.join("transitions_from_bytes");
    let csv = root.join("transitions_csv");
    fs::create_dir_all(&fqt)?;
    fs::create_dir_all(&csv)?;
    for (name, set) in sets()? {
        let bytes = set.to_bytes()?;
        assert_eq!(TransitionSet::from_bytes(&bytes)?, set);
        fs::write(fqt.join(format!("{name}.fqt")), bytes)?;
        // The older one-file layout (the sidecar's lines, then the CSV), so that the seeds
        // reach the metadata parser too.
        let text = format!("{}{}", set.csv_meta_string(), set.to_csv_string()?);
        assert_eq!(TransitionSet::parse_csv(&text)?, set);
        fs::write(csv.join(format!("{name}.csv")), text)?;
    }
    let fqq = root.join("qfunction_from_bytes");
    fs::create_dir_all(&fqq)?;
    for (name, bytes) in q_functions()? {
        fs::write(fqq.join(format!("{name}.fqq")), bytes)?;
    }
    // A plain CSV without `#` lines (the import infers the rest).
    let plain = "episode,step,s0,action,reward,ns0,status\n0,0,0.5,1,-1,0.6,continuing\n\
                 0,1,0.6,0,-1,0.7,goal\n1,0,-0.1,1,-1,-0.2,failure\n";
    TransitionSet::parse_csv(plain)?;
    fs::write(csv.join("plain.csv"), plain)?;
    Ok(())
}
