//! Building sets: views, validation, episode boundaries.

use fqi_transitions::{EpisodeBuilder, EpisodeEnd, Error, Status, TransitionSet};

use crate::{error_of, small_set};

#[test]
fn views_match_what_was_pushed() {
    let set = small_set();
    assert_eq!(set.len(), 5);
    assert_eq!(set.state_dim(), 2);
    assert_eq!(set.states().len(), 10);
    assert_eq!(set.state(2), &[0.1, 5e-324]);
    assert_eq!(set.next_state(2), &[-1.3, 1e300]);
    assert_eq!(set.next_states()[4..6], [-1.3, 1e300]);
    assert_eq!(set.actions(), &[2, 2, 0, 1, 1]);
    assert_eq!(set.rewards(), &[-1.0, 0.0, -1000.0, -1.0, -1.0]);
    let flags: Vec<bool> = set.terminal_flags().collect();
    assert_eq!(flags, [false, true, true, false, false]);
    assert!(set.is_terminal(1) && !set.is_terminal(3));
    let ranges: Vec<_> = set.episodes().iter().map(|e| (e.range(), e.end)).collect();
    assert_eq!(
        ranges,
        [
            (0..2, EpisodeEnd::Terminated),
            (2..3, EpisodeEnd::Terminated),
            (3..4, EpisodeEnd::Truncated),
            (4..5, EpisodeEnd::Open),
        ]
    );
    let header = set.header();
    assert_eq!(
        (header.n_transitions, header.n_episodes, header.n_actions),
        (5, 4, 3)
    );
    assert_eq!(header.plant, "mountain-car");
}

#[test]
fn summary_counts_by_status_and_end() {
    let s = small_set().summary();
    assert_eq!(s.transitions_by_status, [3, 1, 1]);
    assert_eq!(
        (
            s.episodes_goal,
            s.episodes_failure,
            s.episodes_truncated,
            s.episodes_open
        ),
        (1, 1, 1, 1)
    );
    assert_eq!(s.reward_range, Some((-1000.0, 0.0)));
    assert_eq!(
        TransitionSet::new(1, 1).unwrap().summary().reward_range,
        None
    );
}

/// Pushes one transition onto a copy of `small_set()` and checks the error's message; the set
/// must be unchanged.
#[track_caller]
fn check_push_error(state: &[f64], action: u32, reward: f64, next: &[f64], message: &str) {
    let mut set = small_set();
    let before = set.clone();
    let e = error_of(set.push(state, action, reward, next, Status::Continuing));
    assert_eq!(e.to_string(), message);
    assert_eq!(set, before, "a failed push must not change the set");
}

#[test]
fn push_validates_before_storing() {
    check_push_error(
        &[0.0],
        0,
        -1.0,
        &[0.0, 0.0],
        "dimension mismatch: state should have 2 values, but has 1",
    );
    check_push_error(
        &[0.0, 0.0],
        0,
        -1.0,
        &[0.0, 0.0, 0.0],
        "dimension mismatch: next_state should have 2 values, but has 3",
    );
    check_push_error(
        &[0.0, 0.0],
        3,
        -1.0,
        &[0.0, 0.0],
        "action out of range in row 5: action should be in [0, 3), but is 3",
    );
    check_push_error(
        &[0.0, f64::NAN],
        0,
        -1.0,
        &[0.0, 0.0],
        "non-finite value in row 5, column s1: every value should be finite, but this one is NaN",
    );
    check_push_error(
        &[0.0, 0.0],
        0,
        f64::INFINITY,
        &[0.0, 0.0],
        "non-finite value in row 5, column reward: every value should be finite, but this one is inf",
    );
    check_push_error(
        &[0.0, 0.0],
        0,
        -1.0,
        &[f64::NEG_INFINITY, 0.0],
        "non-finite value in row 5, column ns0: every value should be finite, but this one is -inf",
    );
}

#[test]
fn dimensions_are_validated() {
    let e = error_of(TransitionSet::new(0, 3));
    assert_eq!(e.to_string(), "state_dim should be in [1, 65536], but is 0");
    let e = error_of(TransitionSet::new(4, 0));
    assert_eq!(
        e.to_string(),
        "n_actions should be in [1, 4294967295], but is 0"
    );
    let mut set = TransitionSet::new(1, 1).unwrap();
    let params = [("g".to_owned(), f64::NAN)].into();
    assert!(matches!(
        error_of(set.set_plant("x", params)),
        Error::NonFiniteParameter { .. }
    ));
    assert_eq!(set.plant(), "");
}

#[test]
fn episodes_end_on_terminal_status_or_truncation() {
    let mut set = TransitionSet::new(1, 2).unwrap();
    assert!(matches!(error_of(set.end_episode()), Error::NoOpenEpisode));
    set.push(&[0.0], 0, -1.0, &[0.1], Status::Continuing)
        .unwrap();
    set.push(&[0.1], 0, 0.0, &[0.2], Status::Goal).unwrap();
    assert!(!set.has_open_episode());
    assert!(matches!(error_of(set.end_episode()), Error::NoOpenEpisode));
    // After a terminal status, the next push opens a new episode.
    set.push(&[0.0], 1, -1.0, &[0.1], Status::Continuing)
        .unwrap();
    assert_eq!(set.episodes().len(), 2);
    assert_eq!(set.episodes()[1].start, 2);

    // A whole episode cannot follow an open one.
    let mut episode = set.new_episode();
    episode
        .push(&[0.5], 1, -1.0, &[0.6], Status::Continuing)
        .unwrap();
    assert!(matches!(
        error_of(set.append_episode(episode.clone())),
        Error::EpisodeOpen
    ));
    set.end_episode().unwrap();
    episode.truncate().unwrap();
    set.append_episode(episode).unwrap();
    assert_eq!(set.episodes()[2].range(), 3..4);
    assert_eq!(set.episodes()[2].end, EpisodeEnd::Truncated);
    assert_eq!(set.state(3), &[0.5]);
}

#[test]
fn episode_builder_is_validated() {
    let mut set = TransitionSet::new(2, 3).unwrap();
    assert!(matches!(
        error_of(set.append_episode(set.new_episode())),
        Error::EmptyEpisode
    ));
    let mut other = EpisodeBuilder::new(3, 3).unwrap();
    other
        .push(&[0.0; 3], 0, -1.0, &[0.0; 3], Status::Continuing)
        .unwrap();
    let e = error_of(set.append_episode(other));
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                expected: 2,
                found: 3,
                ..
            }
        ),
        "{e}"
    );
    let mut fewer = EpisodeBuilder::new(2, 2).unwrap();
    fewer
        .push(&[0.0; 2], 0, -1.0, &[0.0; 2], Status::Continuing)
        .unwrap();
    assert!(matches!(
        error_of(set.append_episode(fewer)),
        Error::DimensionMismatch { .. }
    ));

    let mut e = set.new_episode();
    e.push(&[0.0; 2], 2, -1000.0, &[9.0; 2], Status::Failure)
        .unwrap();
    assert_eq!(e.end(), EpisodeEnd::Terminated);
    let err = error_of(e.push(&[0.0; 2], 0, -1.0, &[0.0; 2], Status::Continuing));
    assert_eq!(
        err.to_string(),
        "episode already ended (terminated): no transition can follow its end"
    );
    assert!(matches!(error_of(e.truncate()), Error::NoOpenEpisode));
    set.append_episode(e).unwrap();
    assert_eq!(set.len(), 1);
    assert!(set.is_terminal(0));
    assert!(!set.is_empty() && set.episodes()[0].end == EpisodeEnd::Terminated);
}
