//! Unit tests of the keyframe reduction: corners of a piecewise-linear motion found
//! exactly, stillness kept as its two ends, the buffer's room, and every refusal.

use super::*;

/// `n` samples 20 ms apart of two channels: the first rises 1 a sample to sample 25, falls
/// 1 a sample to 75 and rises again; the second is a constant.
fn zigzag(n: usize) -> ([f32; 101], [f32; 202]) {
    let mut times = [0.0; 101];
    let mut values = [0.0; 202];
    for i in 0..n {
        times[i] = i as f32 * 0.02;
        let x = i as f32;
        values[2 * i] = if i <= 25 {
            x
        } else if i <= 75 {
            50.0 - x
        } else {
            x - 100.0
        };
        values[2 * i + 1] = 3.0;
    }
    (times, values)
}

#[test]
fn the_corners_of_a_piecewise_linear_motion_are_exactly_what_is_kept() {
    let (t, v) = zigzag(101);
    let m = Motion::new(&t, &v, 2).unwrap();
    let mut kept = [usize::MAX; 8];
    let r = reduce(&m, 0.01, &mut kept).unwrap();
    assert_eq!(&kept[..r.kept], &[0, 25, 75, 100]);
    assert!(r.worst.error <= 0.01, "{r:?}");
    // The buffer needs no more room than the keyframes: four fit in four.
    let mut four = [0; 4];
    assert_eq!(reduce(&m, 0.01, &mut four).unwrap().kept, 4);
    assert_eq!(four, [0, 25, 75, 100]);
    let mut three = [0; 3];
    assert_eq!(
        reduce(&m, 0.01, &mut three),
        Err(ReduceError::Capacity { capacity: 3 })
    );
    // A tolerance wider than the zigzag's swing (25 either way of the chord) keeps the ends.
    let r = reduce(&m, 26.0, &mut kept).unwrap();
    assert_eq!(&kept[..r.kept], &[0, 100]);
    // The chord from 0 to 0 misses sample 25 by 25 and sample 75 by 25.
    assert_eq!(r.worst.error, 25.0);
    assert!(r.worst.sample == 25 || r.worst.sample == 75);
}

#[test]
fn playback_error_measures_any_choice_of_keyframes() {
    let (t, v) = zigzag(101);
    let m = Motion::new(&t, &v, 2).unwrap();
    // Dropping corner 75: lerp from 25 (value 25) to 100 (value 0) at sample 75 gives
    // 25 - 25 * 50 / 75, against -25.
    let w = playback_error(&m, &[0, 25, 100]).unwrap();
    assert_eq!(w.sample, 75);
    assert!(
        (w.error - (25.0 + 25.0 - 25.0 * 50.0 / 75.0)).abs() < 1e-3,
        "{w:?}"
    );
    // The corners themselves: only the rounding of sample times 20 ms apart is left.
    assert!(playback_error(&m, &[0, 25, 75, 100]).unwrap().error < 1e-4);
    assert_eq!(
        playback_error(&m, &[1, 100]),
        Err(ReduceError::Kept { position: 0 })
    );
    assert_eq!(
        playback_error(&m, &[0, 50]),
        Err(ReduceError::Kept { position: 1 })
    );
    assert_eq!(
        playback_error(&m, &[0, 50, 50, 100]),
        Err(ReduceError::Kept { position: 2 })
    );
}

#[test]
fn a_still_motion_keeps_its_two_ends_and_a_single_sample_itself() {
    let t = [0.0, 0.5, 1.0, 1.5];
    let v = [4.0; 4];
    let m = Motion::new(&t, &v, 1).unwrap();
    assert_eq!(m.departure(), 0.0);
    let mut kept = [0; 4];
    let r = reduce(&m, 0.0, &mut kept).unwrap();
    assert_eq!(&kept[..r.kept], &[0, 3]);
    let one = Motion::new(&t[..1], &v[..1], 1).unwrap();
    let r = reduce(&one, 0.5, &mut kept).unwrap();
    assert_eq!((r.kept, kept[0], r.worst.error), (1, 0, 0.0));
    assert_eq!(
        reduce(&one, 0.5, &mut []),
        Err(ReduceError::Capacity { capacity: 0 })
    );
    let moving = Motion::new(&t, &[4.0, 4.5, 3.0, 4.0], 1).unwrap();
    assert_eq!(moving.departure(), 1.0);
}

#[test]
fn inputs_are_checked_before_anything_is_reduced() {
    let t = [0.0, 1.0, 2.0];
    let v = [0.0; 6];
    assert_eq!(Motion::new(&[], &[], 1), Err(ReduceError::NoSamples));
    assert_eq!(Motion::new(&t, &v, 0), Err(ReduceError::NoChannels));
    assert_eq!(
        Motion::new(&t, &v[..5], 2),
        Err(ReduceError::ValueCount {
            expected: 6,
            got: 5
        })
    );
    assert_eq!(
        Motion::new(&[0.0, 1.0, 1.0], &v, 2),
        Err(ReduceError::TimeNotIncreasing { sample: 2 })
    );
    assert_eq!(
        Motion::new(&[0.0, f32::NAN, 2.0], &v, 2),
        Err(ReduceError::TimeNotIncreasing { sample: 1 })
    );
    assert_eq!(
        Motion::new(&[f32::NEG_INFINITY, 1.0, 2.0], &v, 2),
        Err(ReduceError::TimeNotIncreasing { sample: 0 })
    );
    let mut bad = v;
    bad[3] = f32::INFINITY;
    assert_eq!(
        Motion::new(&t, &bad, 2),
        Err(ReduceError::NotFinite { sample: 1 })
    );
    let m = Motion::new(&t, &v, 2).unwrap();
    for tol in [-0.1, f32::NAN, f32::INFINITY] {
        assert_eq!(reduce(&m, tol, &mut [0; 3]), Err(ReduceError::Tolerance));
    }
}
