//! Ernst et al.'s data protocol on the car on the hill.

use crate::ernst_car::{ByAction, ernst_car_transitions};

#[test]
fn episodes_follow_ernst_et_al_protocol() {
    let t = ernst_car_transitions(50, 2005);
    assert_eq!(t.n_episodes, 50);
    assert_eq!(t.terminal.iter().filter(|&&e| e).count(), 50);
    assert!(*t.terminal.last().unwrap());
    let mut starts = 0;
    for l in 0..t.len() {
        let (p, s) = (t.next_states[2 * l], t.next_states[2 * l + 1]);
        let r = t.rewards[l];
        if t.terminal[l] {
            // The end: failure off the left or too fast, success off the right.
            assert!(
                (r == -1.0 && (p < -1.0 || s.abs() > 3.0))
                    || (r == 1.0 && p > 1.0 && s.abs() <= 3.0)
            );
        } else {
            assert_eq!(r, 0.0);
            assert!((-1.0..=1.0).contains(&p) && s.abs() <= 3.0);
            // Within an episode the next state is the next transition's state.
            assert_eq!(
                &t.states[2 * l + 2..2 * l + 4],
                &t.next_states[2 * l..2 * l + 2]
            );
        }
        if l == 0 || t.terminal[l - 1] {
            assert_eq!(&t.states[2 * l..2 * l + 2], &[-0.5, 0.0]);
            starts += 1;
        }
    }
    assert_eq!(starts, 50);
    let by = ByAction::new(&t);
    assert_eq!(by.rows[0].len() + by.rows[1].len(), t.len());
    // About 58 transitions an episode (Ernst et al.: 58,090 for 1,000).
    let per_episode = t.len() as f64 / 50.0;
    assert!((35.0..90.0).contains(&per_episode), "{per_episode}");
}
