//! Shared helpers: the reference vector files.

use fqi_plants::Status;

/// One row of a reference vector file.
#[derive(Debug, Clone)]
pub(crate) struct Row {
    pub(crate) traj: usize,
    pub(crate) step: usize,
    pub(crate) state: Vec<f64>,
    pub(crate) action: Option<usize>,
    pub(crate) reward: Option<f64>,
    pub(crate) status: Option<Status>,
}

/// Reads `tests/data/<name>`: `traj,step,<state…>,action,reward,status`.
pub(crate) fn read_vectors(name: &str, dim: usize) -> Vec<Row> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("the vector file is readable");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    assert_eq!(header.len(), dim + 5, "header of {name}");
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), dim + 5, "row {line:?}");
            let status = match f[dim + 4] {
                "start" => None,
                "continuing" => Some(Status::Continuing),
                "goal" => Some(Status::Goal),
                "failure" => Some(Status::Failure),
                other => panic!("unknown status {other:?}"),
            };
            Row {
                traj: f[0].parse().unwrap(),
                step: f[1].parse().unwrap(),
                state: f[2..2 + dim].iter().map(|v| v.parse().unwrap()).collect(),
                action: (!f[dim + 2].is_empty()).then(|| f[dim + 2].parse().unwrap()),
                reward: (!f[dim + 3].is_empty()).then(|| f[dim + 3].parse().unwrap()),
                status,
            }
        })
        .collect()
}

/// The rows grouped by trajectory, in file order.
pub(crate) fn trajectories(rows: &[Row]) -> Vec<Vec<Row>> {
    let mut out: Vec<Vec<Row>> = Vec::new();
    for row in rows {
        if row.step == 0 {
            out.push(Vec::new());
        }
        let traj = out.last_mut().expect("a trajectory starts with step 0");
        assert_eq!(
            row.traj,
            rows.iter().find(|r| r.traj == row.traj).unwrap().traj
        );
        assert_eq!(row.step, traj.len(), "steps are consecutive");
        traj.push(row.clone());
    }
    out
}
