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

use crate::reference::{RigModel, Sampling};

/// Most goals in a thousand that may be one tick off the reference in an end-to-end test.
///
/// What rounding alone gives: core's clip time, summed in `f32` one period at a time, runs
/// ahead of `n / rate` by up to about 85 µs after 8 s at 100 Hz (each 0.01 s step rounds the
/// same way within a binade); at the arm's fastest joint speed, 120 °/s, that is about 0.1
/// tick, enough to tip a goal near a half tick. The firmware's 800 ticks of "demo" come out
/// 26 of 4000 goals one tick off (6.5 per mille), the shorter runs none. A real fault (goals
/// truncated instead of rounded, time off by a frame on a slow joint, a clock drifting ten
/// times faster) moves far more than 2 % of goals by one tick, or some by more.
pub const MAX_OFF_BY_ONE_PER_MILLE: usize = 20;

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

/// The whole check of a run: `received` (`[frame][servo]`, the rig's servos in file order)
/// of clip `clip` of `model`, sampled by `sampling` at `rate_hz` and started from `start`,
/// is within a tick of the reference's goals for the same run, keeps the rig's step limit on
/// its own, and has at most [`MAX_OFF_BY_ONE_PER_MILLE`] goals one tick off.
pub fn against_reference(
    label: &str,
    model: &RigModel,
    clip: &str,
    sampling: Sampling,
    rate_hz: f64,
    start: &[i32],
    received: &[Vec<i32>],
) -> Agreement {
    let ids = model.servo_ids();
    let start_wide: Vec<i64> = start.iter().copied().map(i64::from).collect();
    let want = model.goals(clip, sampling, rate_hz, received.len(), &start_wide);
    let agreement = within_a_tick(label, &ids, received, &want);
    if let Some(step) = model.max_step_ticks {
        assert_step_limited(label, &ids, start, received, step);
    }
    agreement.assert_off_by_one_at_most(label, MAX_OFF_BY_ONE_PER_MILLE);
    agreement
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

    /// One servo following a joint that turns 90 degrees in a second: 1024 ticks, about 10
    /// a frame at 100 Hz, under a step limit of 20.
    fn ramp() -> RigModel {
        RigModel::from_toml(
            r#"
bus = { max_step_ticks = 20 }
joints = [{ name = "j" }]
key_poses = [{ name = "up", joints.j.rotate = [0, 0, 90] }]
clips = [{ name = "c", forward = "stop", keyframes = [
    { pose = "base", duration = 1.0 }, { pose = "up", duration = 1.0 },
] }]
servos = [{ id = 7, joint = "j", channel = "z", zero_tick_angle = -180, min = -180, max = 180 }]
"#,
            "ramp",
        )
    }

    #[test]
    fn the_reference_agrees_with_itself_and_not_with_a_late_frame() {
        let model = ramp();
        let own: Vec<Vec<i32>> = model
            .goals("c", Sampling::Lerp, 100.0, 50, &[2048])
            .iter()
            .map(|f| f.iter().map(|&t| t as i32).collect())
            .collect();
        assert_eq!(own[10], [2150], "10.24 ticks a frame, rounded");
        let a = against_reference("own", &model, "c", Sampling::Lerp, 100.0, &[2048], &own);
        assert_eq!(a.off_by_one, 0);
        // The same goals a frame late are ten ticks off.
        let mut late = own.clone();
        late.insert(0, vec![2048]);
        late.pop();
        let r = std::panic::catch_unwind(|| {
            against_reference("late", &model, "c", Sampling::Lerp, 100.0, &[2048], &late)
        });
        assert!(r.is_err(), "a frame late must fail");
    }

    #[test]
    #[should_panic(expected = "frame 0: servo 7 moved from 1900 to 1921, more than 20 ticks")]
    fn against_reference_checks_the_step_limit_of_what_was_received() {
        // Slewing up from 1900, 20 ticks a frame; a first goal one tick further is within a
        // tick of the reference but one tick beyond the step limit.
        let model = ramp();
        let mut got: Vec<Vec<i32>> = model
            .goals("c", Sampling::Lerp, 100.0, 3, &[1900])
            .iter()
            .map(|f| f.iter().map(|&t| t as i32).collect())
            .collect();
        assert_eq!(got, [vec![1920], vec![1940], vec![1960]]);
        got[0] = vec![1921];
        against_reference("jump", &model, "c", Sampling::Lerp, 100.0, &[1900], &got);
    }

    #[test]
    fn transposes() {
        assert_eq!(
            by_frame(&[vec![1, 2, 3], vec![4, 5, 6]]),
            [vec![1, 4], vec![2, 5], vec![3, 6]]
        );
    }
}
