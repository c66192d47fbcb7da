//! ROBOTIS OpenManipulator-X: four revolute joints and a gripper on XM430-W350 servos
//! (IDs 11..15). Lengths in metres from its URDF; rotations in degrees. The gripper node
//! sits at the end effector and carries servo 15's angle on its x channel.
//!
//! At rest (the base pose, every servo at tick 2048) the arm stands with its upper link
//! vertical and its forearm pointing forward along +x.

use super::{rot, NamedKeyPose};
use crate::clip::{ClipPool, ClipSpec, KeyframeIndex, KeyframePool, KeyframeSpec, TerminusAction};
use crate::dynamixel::control_table::ModelNumber;
use crate::dynamixel::ServoId;
use crate::hierarchy::{Hierarchy, NodeIndex, NodeSpec};
use crate::playback::RigRef;
use crate::pool::{HierarchicalPosePool, KeyPoseEntry, PoseIndex};
use crate::pose::{Channels, EulerOrder, SpatialPose};
use crate::servo::{Direction, RotationAxis, ServoMap, ServoSpec};

/// Number of joints (joint1..joint4 and the gripper).
pub const NODE_COUNT: usize = 5;
/// Number of hierarchical poses: the base pose and five key poses.
pub const POSE_COUNT: usize = 6;
/// The Euler order of every rotation.
pub const EULER_ORDER: EulerOrder = EulerOrder::Xyz;

/// Joint names and parents, in depth order.
pub const JOINTS: [NodeSpec<'static>; NODE_COUNT] = [
    NodeSpec::root("joint1"),
    NodeSpec::child("joint2", 0),
    NodeSpec::child("joint3", 1),
    NodeSpec::child("joint4", 2),
    NodeSpec::child("gripper", 3),
];

/// Joint origins relative to their parents (metres); no base rotation.
pub const BASE_POSE: [SpatialPose; NODE_COUNT] = [
    SpatialPose::translation([0.012, 0.0, 0.0]),
    SpatialPose::translation([0.0, 0.0, 0.0595]),
    SpatialPose::translation([0.024, 0.0, 0.128]),
    SpatialPose::translation([0.124, 0.0, 0.0]),
    SpatialPose::translation([0.126, 0.0, 0.0]),
];

/// joint1 turns about z (the base yaw), joints 2..4 about y (pitch), the gripper about x.
pub const CHANNELS: [Channels; NODE_COUNT] = [
    Channels::ROTATE_Z,
    Channels::ROTATE_Y,
    Channels::ROTATE_Y,
    Channels::ROTATE_Y,
    Channels::ROTATE_X,
];

/// Lean forward and down with the gripper open.
pub const REACH_FORWARD: [KeyPoseEntry; 4] = [
    rot(1, [0.0, 40.0, 0.0]),
    rot(2, [0.0, -10.0, 0.0]),
    rot(3, [0.0, 30.0, 0.0]),
    rot(4, [40.0, 0.0, 0.0]),
];

/// Turn the base left and tilt the gripper up.
pub const LOOK_LEFT: [KeyPoseEntry; 2] = [rot(0, [0.0, 0.0, 60.0]), rot(3, [0.0, -20.0, 0.0])];

/// Turn the base right and tilt the gripper up.
pub const LOOK_RIGHT: [KeyPoseEntry; 2] = [rot(0, [0.0, 0.0, -60.0]), rot(3, [0.0, -20.0, 0.0])];

/// Forearm raised, hand tipped up.
pub const WAVE_UP: [KeyPoseEntry; 3] = [
    rot(1, [0.0, -15.0, 0.0]),
    rot(2, [0.0, -60.0, 0.0]),
    rot(3, [0.0, -30.0, 0.0]),
];

/// Forearm raised, hand tipped down.
pub const WAVE_DOWN: [KeyPoseEntry; 3] = [
    rot(1, [0.0, -15.0, 0.0]),
    rot(2, [0.0, -60.0, 0.0]),
    rot(3, [0.0, 30.0, 0.0]),
];

/// The key poses by name, in pool order (pose 1..5).
pub const KEY_POSES: [NamedKeyPose; POSE_COUNT - 1] = [
    NamedKeyPose {
        name: "reach_forward",
        entries: &REACH_FORWARD,
    },
    NamedKeyPose {
        name: "look_left",
        entries: &LOOK_LEFT,
    },
    NamedKeyPose {
        name: "look_right",
        entries: &LOOK_RIGHT,
    },
    NamedKeyPose {
        name: "wave_up",
        entries: &WAVE_UP,
    },
    NamedKeyPose {
        name: "wave_down",
        entries: &WAVE_DOWN,
    },
];

/// The arm's hierarchy, built at compile time.
pub static HIERARCHY: Hierarchy<NODE_COUNT> = match Hierarchy::from_specs(&JOINTS) {
    Ok(h) => h,
    Err(_) => panic!("the built-in OpenManipulator-X hierarchy is invalid"),
};

/// The arm's pose pool, built at compile time.
pub static POOL: HierarchicalPosePool<'static, NODE_COUNT, POSE_COUNT> =
    match HierarchicalPosePool::from_tables(
        &HIERARCHY,
        EULER_ORDER,
        &CHANNELS,
        &BASE_POSE,
        &super::key_entries(&KEY_POSES),
    ) {
        Ok(p) => p,
        Err(_) => panic!("the built-in OpenManipulator-X pose pool is invalid"),
    };

/// Model number of the XM430-W350, the arm's servo.
pub const SERVO_MODEL_NUMBER: ModelNumber = ModelNumber(1020);

/// Bus rate of the arm, bits per second.
pub const BAUD_RATE: u32 = 1_000_000;

const fn servo(id: u8, joint: u16, axis: RotationAxis, min_deg: f32, max_deg: f32) -> ServoSpec {
    let id = match ServoId::new(id) {
        Some(i) => i,
        None => panic!("servo ID out of range"),
    };
    // Tick 2048 is the joint's zero, as in ROBOTIS' SDK.
    match ServoSpec::new(
        id,
        SERVO_MODEL_NUMBER,
        NodeIndex(joint),
        axis,
        Direction::Normal,
        -180.0,
        min_deg,
        max_deg,
    ) {
        Ok(s) => s,
        Err(_) => panic!("a built-in OpenManipulator-X servo is invalid"),
    }
}

/// The servo map: IDs 11..14 drive joint1..joint4, 15 the gripper. Limits are the URDF's
/// in degrees (j1 ±π is trimmed to 179.9 so that its maximum fits tick 4095; j2 ±1.5 rad;
/// j3 -1.5..1.4 rad; j4 -1.7..1.97 rad; gripper servo -1.52..0.92 rad).
pub const SERVOS: [ServoSpec; 5] = [
    servo(11, 0, RotationAxis::Z, -179.9, 179.9),
    servo(12, 1, RotationAxis::Y, -85.94, 85.94),
    servo(13, 2, RotationAxis::Y, -85.94, 80.21),
    servo(14, 3, RotationAxis::Y, -97.4, 112.87),
    servo(15, 4, RotationAxis::X, -87.09, 52.71),
];

/// Number of servos.
pub const SERVO_COUNT: usize = SERVOS.len();

/// The servo map, built at compile time.
pub static SERVO_MAP: ServoMap<SERVO_COUNT> = match ServoMap::from_specs(&SERVOS, NODE_COUNT) {
    Ok(m) => m,
    Err(_) => panic!("the built-in OpenManipulator-X servo map is invalid"),
};

/// The most a goal moves per frame, ticks: `max_step_ticks` of `rigs/openmanipulator-x.toml`.
pub const MAX_STEP_TICKS: u32 = 50;

const fn kf(duration_s: f32, pose: u16) -> KeyframeSpec {
    KeyframeSpec::new(duration_s, PoseIndex(pose))
}

/// Keyframes of all clips, clip after clip (poses: 0 base, 1 reach_forward, 2 look_left,
/// 3 look_right, 4 wave_up, 5 wave_down).
pub const KEYFRAMES: [KeyframeSpec; 14] = [
    // demo: every move once
    kf(1.0, 0),
    kf(1.5, 1),
    kf(1.0, 2),
    kf(1.5, 3),
    kf(0.5, 4),
    kf(0.5, 5),
    kf(0.5, 4),
    kf(0.5, 5),
    // reach
    kf(1.0, 0),
    kf(1.0, 1),
    // look_around
    kf(1.0, 2),
    kf(1.0, 3),
    // wave
    kf(0.4, 4),
    kf(0.4, 5),
];

/// The arm's keyframes, built at compile time.
pub static KEYFRAME_POOL: KeyframePool<KEYFRAME_COUNT> = match KeyframePool::from_specs(&KEYFRAMES)
{
    Ok(k) => k,
    Err(_) => panic!("the built-in OpenManipulator-X keyframes are invalid"),
};

/// The clips: "demo" (every move, looping), "reach" and "wave" (ping-pong), "look_around"
/// (looping).
pub const CLIPS: [ClipSpec<'static>; 4] = [
    ClipSpec::new("demo", KeyframeIndex(0), KeyframeIndex(7)),
    ClipSpec::new("reach", KeyframeIndex(8), KeyframeIndex(9))
        .with_terminus(TerminusAction::PingPong, TerminusAction::PingPong),
    ClipSpec::new("look_around", KeyframeIndex(10), KeyframeIndex(11)),
    ClipSpec::new("wave", KeyframeIndex(12), KeyframeIndex(13))
        .with_terminus(TerminusAction::PingPong, TerminusAction::PingPong),
];

/// The arm's clips, built at compile time.
pub static CLIP_POOL: ClipPool<'static, KEYFRAME_COUNT, CLIP_COUNT> =
    match ClipPool::from_specs(&KEYFRAME_POOL, &CLIPS) {
        Ok(c) => c,
        Err(_) => panic!("the built-in OpenManipulator-X clips are invalid"),
    };

/// Number of keyframes over all clips.
pub const KEYFRAME_COUNT: usize = KEYFRAMES.len();
/// Number of clips.
pub const CLIP_COUNT: usize = CLIPS.len();

/// Everything playback reads of the arm.
pub static RIG: RigRef<'static, NODE_COUNT, POSE_COUNT, KEYFRAME_COUNT, CLIP_COUNT, SERVO_COUNT> =
    RigRef {
        pool: &POOL,
        clips: &CLIP_POOL,
        servos: &SERVO_MAP,
        max_step_ticks: Some(MAX_STEP_TICKS),
    };
