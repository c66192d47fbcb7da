//! Goals received against the reference's: servo by servo, frame by frame, within one tick,
//! with the one-tick differences counted; and the step limit checked on the received goals
//! alone.
//!
//! Why a tick and not equality: core computes in `f32` (clip time summed frame by frame,
//! angles and ticks in single precision), the reference in `f64` from `n / rate`. A goal whose
//! exact value lies close to a half tick can round either way, so the two may differ by one
//! there; anything more is a difference of meaning. The reference is fed its own previous
//! goals, so a one-tick difference never compounds through the step limiter (clamping is
//! 1-Lipschitz in both the target and the previous goal), which is also why the step limit
//! of the received sequence is checked separately, against that sequence itself.

/// How well a run of received goals agreed with the reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Agreement {
    /// Goals compared (frames times servos).
    pub goals: usize,
    /// Goals that differ from the reference's by exactly one tick.
    pub off_by_one: usize,
}

impl Agreement {
    /// Panics unless at most `per_mille` goals in a thousand were one tick off.
    pub fn assert_off_by_one_at_most(&self, label: &str, per_mille: usize) {
        assert!(
            self.off_by_one * 1000 <= self.goals * per_mille,
            "{label}: {} of {} goals one tick off the reference, more than {per_mille} per \
             mille: rounding alone does not do that",
            self.off_by_one,
            self.goals
        );
    }
}

/// Checks `got` (`[frame][servo]`, the servos `ids` in order) against the reference's `want`
/// (the same shape): the same number of frames and servos, every goal within one tick.
/// Prints and returns how many were one tick off.
pub fn within_a_tick(label: &str, ids: &[u8], got: &[Vec<i32>], want: &[Vec<i64>]) -> Agreement {
    assert_eq!(
        got.len(),
        want.len(),
        "{label}: {} frames received, the reference has {}",
        got.len(),
        want.len()
    );
    let mut agreement = Agreement {
        goals: 0,
        off_by_one: 0,
    };
    for (frame, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g.len(), ids.len(), "{label}: frame {frame}: {g:?}");
        assert_eq!(
            w.len(),
            ids.len(),
            "{label}: frame {frame}: reference {w:?}"
        );
        for ((&id, &g), &w) in ids.iter().zip(g).zip(w) {
            let off = (i64::from(g) - w).abs();
            assert!(
                off <= 1,
                "{label}: frame {frame}: servo {id} got {g}, the reference says {w}"
            );
            agreement.goals += 1;
            agreement.off_by_one += usize::from(off == 1);
        }
    }
    eprintln!(
        "{label}: {} of {} goals one tick off the reference, the rest equal",
        agreement.off_by_one, agreement.goals
    );
    agreement
}

/// Checks that no goal of `got` (`[frame][servo]`) moves more than `max_step_ticks` from the
/// previous one received, the first from `start`.
pub fn assert_step_limited(
    label: &str,
    ids: &[u8],
    start: &[i32],
    got: &[Vec<i32>],
    max_step_ticks: u32,
) {
    let mut previous = start.to_vec();
    for (frame, goals) in got.iter().enumerate() {
        for ((&id, &g), &p) in ids.iter().zip(goals).zip(&previous) {
            assert!(
                g.abs_diff(p) <= max_step_ticks,
                "{label}: frame {frame}: servo {id} moved from {p} to {g}, more than \
                 {max_step_ticks} ticks"
            );
        }
        previous.clone_from(goals);
    }
}

/// Goals per servo (`[servo][frame]`, as a bus records them) turned into `[frame][servo]`.
pub fn by_frame(by_servo: &[Vec<i32>]) -> Vec<Vec<i32>> {
    let frames = by_servo.first().map_or(0, Vec::len);
    assert!(
        by_servo.iter().all(|s| s.len() == frames),
        "every servo received the same number of goals: {:?}",
        by_servo.iter().map(Vec::len).collect::<Vec<_>>()
    );
    (0..frames)
        .map(|f| by_servo.iter().map(|s| s[f]).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_one_tick_differences() {
        let a = within_a_tick(
            "t",
            &[1, 2],
            &[vec![10, 20], vec![11, 19]],
            &[vec![10, 20], vec![10, 20]],
        );
        assert_eq!(
            a,
            Agreement {
                goals: 4,
                off_by_one: 2
            }
        );
        a.assert_off_by_one_at_most("t", 500);
    }

    #[test]
    #[should_panic(expected = "frame 1: servo 2 got 22, the reference says 20")]
    fn two_ticks_off_fails() {
        within_a_tick(
            "t",
            &[1, 2],
            &[vec![10, 20], vec![10, 22]],
            &[vec![10, 20], vec![10, 20]],
        );
    }

    #[test]
    #[should_panic(expected = "1 of 4 goals one tick off")]
    fn too_many_one_tick_differences_fail() {
        Agreement {
            goals: 4,
            off_by_one: 1,
        }
        .assert_off_by_one_at_most("t", 200);
    }

    #[test]
    #[should_panic(expected = "2 frames received, the reference has 1")]
    fn a_missing_frame_fails() {
        within_a_tick("t", &[1], &[vec![1], vec![1]], &[vec![1]]);
    }

    #[test]
    fn steps_up_to_the_limit_pass() {
        assert_step_limited("t", &[1], &[0], &[vec![5], vec![0], vec![-5]], 5);
    }

    #[test]
    #[should_panic(expected = "frame 0: servo 1 moved from 0 to 6")]
    fn the_first_goal_is_limited_from_the_start() {
        assert_step_limited("t", &[1], &[0], &[vec![6]], 5);
    }

    #[test]
    fn transposes() {
        assert_eq!(
            by_frame(&[vec![1, 2, 3], vec![4, 5, 6]]),
            [vec![1, 4], vec![2, 5], vec![3, 6]]
        );
    }
}
