//! Invariants over arbitrary states (proptest).

use std::f64::consts::PI;

use fqi_plants::{Acrobot, AcrobotParams, MountainCar, Plant, Status, Step};
use nalgebra::{Vector2, Vector4};
use proptest::prelude::*;

proptest! {
    #[test]
    fn acrobot_angles_come_back_in_minus_pi_to_pi(
        t1 in -1e6f64..1e6, t2 in -1e6f64..1e6, w1 in -12.0f64..12.0, w2 in -28.0f64..28.0, a in 0usize..3,
    ) {
        for params in [AcrobotParams::paper(), AcrobotParams::gymnasium()] {
            let plant = Acrobot::new(params).unwrap();
            let step = plant.step(&Vector4::new(t1, t2, w1, w2), a);
            let s = step.next_state;
            prop_assert!((-PI..PI).contains(&s[0]) && (-PI..PI).contains(&s[1]), "{s:?}");
            let beyond = s[2].abs() > 4.0 * PI || s[3].abs() > 9.0 * PI;
            prop_assert_eq!(step.status == Status::Failure, beyond);
            prop_assert_eq!(step.status == Status::Goal, !beyond && plant.is_goal(&s));
            prop_assert_eq!(step.reward, step.status.reward());
        }
    }

    #[test]
    fn mountain_car_status_follows_the_bounds(x in -2.0f64..2.0, v in -5.0f64..5.0, a in 0usize..2) {
        let step = MountainCar::paper().step(&Vector2::new(x, v), a);
        let s = step.next_state;
        let expected = if s[0] < -2.0 || s[0] > 2.0 || s[1].abs() > 5.0 {
            Status::Failure
        } else if s[0] >= 1.0 {
            Status::Goal
        } else {
            Status::Continuing
        };
        prop_assert_eq!(step.status, expected);
        prop_assert_eq!(step.reward, expected.reward());
    }

    #[test]
    fn batched_equals_one_at_a_time(
        lanes in proptest::collection::vec((-0.3f64..0.3, -3.0f64..3.0, 0usize..2), 1..80),
    ) {
        let car = MountainCar::paper();
        let states: Vec<Vector2<f64>> = lanes.iter().map(|&(x, v, _)| Vector2::new(x, v)).collect();
        let actions: Vec<usize> = lanes.iter().map(|&(_, _, a)| a).collect();
        let mut next = vec![Step { next_state: Vector2::zeros(), reward: 0.0, status: Status::Continuing }; states.len()];
        car.step_batch(&states, &actions, &mut next);
        for ((s, &a), b) in states.iter().zip(&actions).zip(&next) {
            let one = car.step(s, a);
            prop_assert_eq!(one.next_state[0].to_bits(), b.next_state[0].to_bits());
            prop_assert_eq!(one.next_state[1].to_bits(), b.next_state[1].to_bits());
            prop_assert_eq!(one.status, b.status);
        }
    }
}
