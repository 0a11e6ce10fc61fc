//! Collects a few episodes of a toy one-dimensional task into a transition set, saves it as
//! `.fqt` and as CSV in the system's temporary directory, and loads both back.
//!
//! Run with `cargo run -p fqi-transitions --example collect_and_save`.

use std::collections::BTreeMap;

use fqi_transitions::{EpisodeEnd, Status, TransitionSet};

fn main() -> Result<(), fqi_transitions::Error> {
    // A walk on a line: action 0 steps left, action 1 steps right; reaching 1.0 is the goal.
    let mut set = TransitionSet::new(1, 2)?;
    set.set_plant("line-walk", BTreeMap::from([("step".to_owned(), 0.25)]))?;
    set.metadata_mut()
        .insert("policy".to_owned(), "always right".to_owned());
    for start in [0.0, 0.5, -3.0] {
        let mut episode = set.new_episode();
        let mut x: f64 = start;
        for _ in 0..8 {
            let next = x + 0.25;
            let (reward, status) = if next >= 1.0 {
                (0.0, Status::Goal)
            } else {
                (-1.0, Status::Continuing)
            };
            episode.push(&[x], 1, reward, &[next], status)?;
            if status.is_terminal() {
                break;
            }
            x = next;
        }
        if episode.end() != EpisodeEnd::Terminated {
            episode.truncate()?; // the step limit of 8 was hit
        }
        set.append_episode(episode)?;
    }

    let dir = std::env::temp_dir();
    let (fqt, csv) = (dir.join("line-walk.fqt"), dir.join("line-walk.csv"));
    set.save(&fqt)?;
    set.save_csv(&csv)?;
    let from_fqt = TransitionSet::load(&fqt)?;
    let from_csv = TransitionSet::load_csv(&csv)?;
    assert_eq!(from_fqt, set);
    assert_eq!(from_csv, set);

    let summary = set.summary();
    // An example's output is its point.
    #[allow(clippy::print_stdout)]
    {
        println!(
            "{} transitions in {} episodes ({} reached the goal, {} truncated); files: {} and {}",
            set.len(),
            set.episodes().len(),
            summary.episodes_goal,
            summary.episodes_truncated,
            fqt.display(),
            csv.display()
        );
    }
    Ok(())
}
