//! Building keyframe pools, clip pools and controllers: const construction into statics,
//! every build error (bad durations above all), and the Display output the terminal viewer
//! prints.

use armature_core::clip::{
    ClipController, ClipError, ClipIndex, ClipPool, ClipSpec, KeyframeIndex, KeyframePool,
    KeyframeSpec, PlaybackDirection, TerminusAction,
};
use armature_core::pool::PoseIndex;

const fn kf(duration_s: f32, pose: u16) -> KeyframeSpec {
    KeyframeSpec::new(duration_s, PoseIndex(pose))
}

const fn k(i: u16) -> KeyframeIndex {
    KeyframeIndex(i)
}

static KEYFRAMES: KeyframePool<8> =
    match KeyframePool::from_specs(&[kf(0.5, 1), kf(1.0, 2), kf(0.5, 3), kf(0.25, 4)]) {
        Ok(p) => p,
        Err(_) => panic!("bad keyframes"),
    };

// Clip 0 names clip 1 before it exists: from_specs resolves targets once all are in.
static CLIPS: ClipPool<'static, 8, 4> = match ClipPool::from_specs(
    &KEYFRAMES,
    &[
        ClipSpec::new("walk", k(0), k(2))
            .with_terminus(TerminusAction::Play(ClipIndex(1)), TerminusAction::Stop),
        ClipSpec::new("rest", k(3), k(3)),
    ],
) {
    Ok(p) => p,
    Err(_) => panic!("bad clips"),
};

#[test]
fn static_pools_hold_what_was_built() {
    assert_eq!(KEYFRAMES.count(), 4);
    assert_eq!(KEYFRAMES.capacity(), 8);
    let third = KEYFRAMES.keyframe(k(2)).unwrap();
    assert_eq!(third.duration_s(), 0.5);
    assert_eq!(third.duration_inv_per_s(), 2.0);
    assert_eq!(third.pose(), PoseIndex(3));
    assert!(KEYFRAMES.keyframe(k(4)).is_none());

    assert_eq!(CLIPS.count(), 2);
    let walk = CLIPS.clip(ClipIndex(0)).unwrap();
    assert_eq!(walk.name().as_str(), "walk");
    assert_eq!((walk.first(), walk.last()), (k(0), k(2)));
    assert_eq!(walk.keyframe_count(), 3);
    assert_eq!(walk.duration_s(), 2.0);
    assert_eq!(walk.duration_inv_per_s(), 0.5);
    assert_eq!(walk.forward_terminus(), TerminusAction::Play(ClipIndex(1)));
    assert_eq!(walk.reverse_terminus(), TerminusAction::Stop);
    assert!(walk.contains(k(2)) && !walk.contains(k(3)));
    assert_eq!(CLIPS.index_of("rest"), Some(ClipIndex(1)));
    assert_eq!(CLIPS.index_of("run"), None);
    assert!(CLIPS.clip(ClipIndex(2)).is_none());
}

#[test]
fn zero_negative_and_non_finite_durations_are_errors() {
    for bad in [
        0.0,
        -0.0,
        -0.5,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        1e-40,
    ] {
        let r = KeyframePool::<4>::from_specs(&[kf(1.0, 1), kf(bad, 2)]);
        match r {
            Err(ClipError::KeyframeDuration {
                keyframe,
                duration_s,
            }) => {
                assert_eq!(keyframe, k(1));
                assert!(duration_s.to_bits() == bad.to_bits());
            }
            other => panic!("{bad}: expected a duration error, got {other:?}"),
        }
    }
}

/// A rig builds keyframes and then clips over them: a bad duration stops the build before
/// any clip can refer to the keyframe.
const fn build_rig(duration_s: f32) -> Result<usize, ClipError> {
    let keys = match KeyframePool::<4>::from_specs(&[kf(0.5, 1), kf(duration_s, 2)]) {
        Ok(k) => k,
        Err(e) => return Err(e),
    };
    match ClipPool::<4, 2>::from_specs(&keys, &[ClipSpec::new("c", k(0), k(1))]) {
        Ok(c) => Ok(c.count()),
        Err(e) => Err(e),
    }
}

#[test]
fn a_clip_over_a_bad_keyframe_cannot_be_built() {
    assert_eq!(build_rig(0.5), Ok(1));
    assert_eq!(
        build_rig(0.0),
        Err(ClipError::KeyframeDuration {
            keyframe: k(1),
            duration_s: 0.0
        })
    );
    assert_eq!(
        build_rig(-1.0),
        Err(ClipError::KeyframeDuration {
            keyframe: k(1),
            duration_s: -1.0
        })
    );
    // And the keyframe never enters a pool built by hand either.
    let mut keys = KeyframePool::<4>::new();
    assert!(keys.push(-2.0, PoseIndex(1)).is_err());
    assert!(keys.is_empty());
    let clips = ClipPool::<4, 2>::from_specs(&keys, &[ClipSpec::new("c", k(0), k(0))]);
    assert!(matches!(
        clips,
        Err(ClipError::KeyframeOutOfRange { count: 0, .. })
    ));
}

#[test]
fn capacity_overflows_are_errors() {
    assert_eq!(
        KeyframePool::<2>::from_specs(&[kf(1.0, 1), kf(1.0, 1), kf(1.0, 1)]),
        Err(ClipError::KeyframeCapacity { capacity: 2 })
    );
    let mut clips = ClipPool::<8, 1>::new(&KEYFRAMES);
    assert_eq!(clips.push(ClipSpec::new("a", k(0), k(0))), Ok(ClipIndex(0)));
    assert_eq!(
        clips.push(ClipSpec::new("b", k(0), k(0))),
        Err(ClipError::ClipCapacity { capacity: 1 })
    );
    assert_eq!(clips.count(), 1);
}

#[test]
fn empty_and_out_of_range_clips_are_errors() {
    let mut clips = ClipPool::<8, 4>::new(&KEYFRAMES);
    assert_eq!(
        clips.push(ClipSpec::new("backwards", k(2), k(1))),
        Err(ClipError::EmptyClip {
            clip: ClipIndex(0),
            first: k(2),
            last: k(1)
        })
    );
    assert_eq!(
        clips.push(ClipSpec::new("past", k(3), k(4))),
        Err(ClipError::KeyframeOutOfRange {
            clip: ClipIndex(0),
            keyframe: k(4),
            count: 4
        })
    );
    assert!(clips.is_empty());
}

#[test]
fn overflowing_clip_duration_is_an_error() {
    let keys = KeyframePool::<2>::from_specs(&[kf(3e38, 1), kf(3e38, 2)]).unwrap();
    let r = ClipPool::<2, 1>::from_specs(&keys, &[ClipSpec::new("long", k(0), k(1))]);
    assert!(matches!(
        r,
        Err(ClipError::ClipDuration { clip: ClipIndex(0), duration_s }) if duration_s.is_infinite()
    ));
}

#[test]
fn clip_names_are_checked() {
    let mut clips = ClipPool::<8, 4>::new(&KEYFRAMES);
    assert_eq!(
        clips.push(ClipSpec::new("", k(0), k(0))),
        Err(ClipError::ClipName {
            clip: ClipIndex(0),
            len: 0
        })
    );
    let long = "abcdefghijklmnopqrstuvwxyz012345"; // 32 bytes
    assert_eq!(
        clips.push(ClipSpec::new(long, k(0), k(0))),
        Err(ClipError::ClipName {
            clip: ClipIndex(0),
            len: 32
        })
    );
    assert!(clips.push(ClipSpec::new(&long[..31], k(0), k(0))).is_ok());
    assert_eq!(
        clips.push(ClipSpec::new(&long[..31], k(1), k(1))),
        Err(ClipError::DuplicateClipName {
            clip: ClipIndex(1),
            first: ClipIndex(0)
        })
    );
}

#[test]
fn play_targets_are_checked() {
    let play = |c| TerminusAction::Play(ClipIndex(c));
    let r = ClipPool::<8, 4>::from_specs(
        &KEYFRAMES,
        &[ClipSpec::new("a", k(0), k(0)).with_terminus(play(2), TerminusAction::Loop)],
    );
    assert_eq!(
        r,
        Err(ClipError::ClipOutOfRange {
            clip: ClipIndex(2),
            count: 1
        })
    );

    // push: itself or earlier clips only; later ones are linked once they exist.
    let mut clips = ClipPool::<8, 4>::new(&KEYFRAMES);
    let a = ClipSpec::new("a", k(0), k(1));
    assert!(clips.push(a.with_terminus(play(1), play(0))).is_err());
    assert_eq!(
        clips.push(a.with_terminus(play(0), play(0))),
        Ok(ClipIndex(0))
    );
    assert_eq!(clips.push(ClipSpec::new("b", k(2), k(3))), Ok(ClipIndex(1)));
    assert_eq!(
        clips.set_terminus_actions(ClipIndex(0), play(1), TerminusAction::PingPong),
        Ok(())
    );
    let c = clips.clip(ClipIndex(0)).unwrap();
    assert_eq!(c.forward_terminus(), play(1));
    assert_eq!(c.reverse_terminus(), TerminusAction::PingPong);
    assert_eq!(
        clips.set_terminus_actions(ClipIndex(0), play(2), TerminusAction::Loop),
        Err(ClipError::ClipOutOfRange {
            clip: ClipIndex(2),
            count: 2
        })
    );
    assert_eq!(
        clips.set_terminus_actions(ClipIndex(5), TerminusAction::Loop, TerminusAction::Loop),
        Err(ClipError::ClipOutOfRange {
            clip: ClipIndex(5),
            count: 2
        })
    );
}

#[test]
fn controllers_check_their_clip_and_name() {
    let ctl = ClipController::new("ctl", &CLIPS, ClipIndex(1)).unwrap();
    assert_eq!(ctl.name().as_str(), "ctl");
    assert_eq!(ctl.clip_index(), ClipIndex(1));
    assert_eq!(ctl.keyframe_index(), k(3));
    assert_eq!(ctl.direction(), PlaybackDirection::Forward);
    assert_eq!(ctl.speed(), 1.0);
    assert_eq!(ctl.terminus_override(), (None, None));
    assert_eq!(
        ClipController::new("ctl", &CLIPS, ClipIndex(2)).err(),
        Some(ClipError::ClipOutOfRange {
            clip: ClipIndex(2),
            count: 2
        })
    );
    assert_eq!(
        ClipController::new("", &CLIPS, ClipIndex(0)).err(),
        Some(ClipError::ControllerName { len: 0 })
    );
}

#[test]
fn a_controller_can_be_built_in_a_const() {
    static CTL: ClipController<'static, 8, 4> =
        match ClipController::new("idle", &CLIPS, ClipIndex(0)) {
            Ok(c) => c,
            Err(_) => panic!("bad controller"),
        };
    assert_eq!(CTL.clip().name().as_str(), "walk");
    let mut ctl = CTL.clone();
    ctl.update(0.75).unwrap();
    assert_eq!(ctl.keyframe_index(), k(1));
}

#[test]
fn display_shows_every_member() {
    assert_eq!(
        KEYFRAMES.keyframe(k(1)).unwrap().to_string(),
        "pose 2 for 1.000 s (1/duration 1.000 /s)"
    );
    assert_eq!(
        CLIPS.clip(ClipIndex(0)).unwrap().to_string(),
        "\"walk\": keyframes 0..=2 (3), 2.000 s (1/duration 0.500 /s), \
         forward end: play clip 1, reverse end: stop"
    );
    let mut ctl = ClipController::new("left arm", &CLIPS, ClipIndex(0)).unwrap();
    ctl.update(0.75).unwrap();
    ctl.set_speed(-1.5).unwrap();
    ctl.set_terminus_override(None, Some(TerminusAction::PingPong))
        .unwrap();
    assert_eq!(
        ctl.to_string(),
        "\"left arm\": clip 0 \"walk\", keyframe 1 at 0.250 of 1.000 s (u 0.250), \
         clip time 0.750 of 2.000 s (u 0.375), forward at speed -1.500, \
         forward end: play clip 1, reverse end: ping-pong (override)"
    );
}

#[test]
fn every_error_says_something() {
    let errors = [
        ClipError::KeyframeDuration {
            keyframe: k(1),
            duration_s: -1.0,
        },
        ClipError::KeyframeCapacity { capacity: 2 },
        ClipError::ClipCapacity { capacity: 2 },
        ClipError::ClipName {
            clip: ClipIndex(0),
            len: 40,
        },
        ClipError::DuplicateClipName {
            clip: ClipIndex(1),
            first: ClipIndex(0),
        },
        ClipError::EmptyClip {
            clip: ClipIndex(0),
            first: k(2),
            last: k(1),
        },
        ClipError::KeyframeOutOfRange {
            clip: ClipIndex(0),
            keyframe: k(9),
            count: 4,
        },
        ClipError::ClipDuration {
            clip: ClipIndex(0),
            duration_s: f32::INFINITY,
        },
        ClipError::ClipOutOfRange {
            clip: ClipIndex(3),
            count: 2,
        },
        ClipError::KeyframeNotInClip {
            clip: ClipIndex(0),
            keyframe: k(3),
        },
        ClipError::ControllerName { len: 0 },
        ClipError::NonFiniteTime { time_s: f32::NAN },
        ClipError::NonFiniteSpeed {
            speed: f32::INFINITY,
        },
    ];
    for e in errors {
        assert!(!e.to_string().is_empty(), "{e:?}");
    }
    // No float is formatted (firmware that reports these links no float formatting); the
    // value stays in the error's field for the caller.
    assert_eq!(
        errors[0].to_string(),
        "keyframe 1: the duration is not a positive finite number of seconds with a finite \
         reciprocal"
    );
    for e in errors {
        let text = e.to_string();
        assert!(
            !["-1 s", "inf s", "NaN s", "speed inf"]
                .iter()
                .any(|f| text.contains(f)),
            "{text}"
        );
    }
    assert_eq!(
        errors[5].to_string(),
        "clip 0: last keyframe 1 comes before first keyframe 2, so it holds no keyframe"
    );
}
