//! Keyframe reduction over random motions (any number of channels, uneven sample times,
//! random walks of any size): the keyframes kept run from the first sample to the last,
//! lerp through them stays within the tolerance of every sample, measured here in double
//! precision from the samples alone, the worst error reported is that measurement, and a
//! buffer as long as the keyframes is all the room the reduction needs.

use armature_core::reduce::{reduce, Motion, ReduceError};
use proptest::prelude::*;

/// What single precision may add to an error measured on values of this size.
fn slop(values: &[f32]) -> f64 {
    let biggest = values.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    4e-6 * (1.0 + f64::from(biggest))
}

/// The error of lerp through `kept` at every sample, in f64, and its largest value.
fn worst_by_hand(times: &[f32], values: &[f32], channels: usize, kept: &[usize]) -> f64 {
    let mut worst = 0.0f64;
    for pair in kept.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let (ta, tb) = (f64::from(times[a]), f64::from(times[b]));
        for k in a..=b {
            let u = (f64::from(times[k]) - ta) / (tb - ta);
            for c in 0..channels {
                let va = f64::from(values[a * channels + c]);
                let vb = f64::from(values[b * channels + c]);
                let v = f64::from(values[k * channels + c]);
                worst = worst.max((v - (va + (vb - va) * u)).abs());
            }
        }
    }
    worst
}

fn motion() -> impl Strategy<Value = (Vec<f32>, Vec<f32>, usize)> {
    (1usize..6, 1usize..300, 0.1f32..50.0).prop_flat_map(|(channels, n, step)| {
        (
            prop::collection::vec(0.001f32..0.1, n),
            prop::collection::vec(-step..step, n * channels),
            Just(channels),
        )
            .prop_map(|(gaps, steps, channels)| {
                let mut t = 0.0f32;
                let times = gaps
                    .iter()
                    .map(|g| {
                        t += g;
                        t
                    })
                    .collect();
                // A random walk per channel: motion that wanders, as a hand does.
                let mut values = steps;
                for i in channels..values.len() {
                    values[i] += values[i - channels];
                }
                (times, values, channels)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn lerp_through_the_keyframes_stays_within_the_tolerance_of_every_sample(
        (times, values, channels) in motion(),
        tolerance in 0.0f32..5.0,
    ) {
        let m = Motion::new(&times, &values, channels).unwrap();
        let n = times.len();
        let mut kept = vec![usize::MAX; n];
        let r = reduce(&m, tolerance, &mut kept).unwrap();
        let kept = &kept[..r.kept];
        prop_assert_eq!(kept[0], 0);
        prop_assert_eq!(*kept.last().unwrap(), n - 1);
        prop_assert!(kept.windows(2).all(|w| w[0] < w[1]), "{:?}", kept);
        let by_hand = worst_by_hand(&times, &values, channels, kept);
        let slop = slop(&values);
        prop_assert!(by_hand <= f64::from(tolerance) + slop, "{} > {}", by_hand, tolerance);
        prop_assert!((by_hand - f64::from(r.worst.error)).abs() <= slop, "{} vs {:?}", by_hand, r.worst);
        // The room the reduction needs is the keyframes it keeps, and no more.
        let mut exact = vec![0; r.kept];
        prop_assert_eq!(reduce(&m, tolerance, &mut exact).unwrap().kept, r.kept);
        prop_assert_eq!(&exact[..], kept);
        let mut short = vec![0; r.kept - 1];
        prop_assert_eq!(
            reduce(&m, tolerance, &mut short),
            Err(ReduceError::Capacity { capacity: r.kept - 1 })
        );
    }

    #[test]
    fn a_zero_tolerance_keeps_every_sample_off_a_straight_line(
        (times, values, channels) in motion(),
    ) {
        let m = Motion::new(&times, &values, channels).unwrap();
        let mut kept = vec![0; times.len()];
        let r = reduce(&m, 0.0, &mut kept).unwrap();
        // Random walks are never exactly straight, so nearly every sample stays; lerp
        // through them all is exact.
        prop_assert!(r.worst.error == 0.0, "{:?}", r);
    }
}
