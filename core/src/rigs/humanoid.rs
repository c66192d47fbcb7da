//! The reference humanoid: the 32-joint skeleton of the lab's reference design (z up, the
//! root 3.6 units above the ground), its channels, its base pose, and three key poses that
//! each move a telling subset of joints: arms raised with elbows bent, a knee bend, and the
//! root stepping and turning.
//!
//! Signs: "_r" joints sit at +x, "_l" at -x; the figure faces +y (its knees bend towards +y).

use super::{rot, NamedKeyPose};
use crate::clip::{ClipPool, ClipSpec, KeyframeIndex, KeyframePool, KeyframeSpec};
use crate::dynamixel::control_table::ModelNumber;
use crate::dynamixel::ServoId;
use crate::hierarchy::{Hierarchy, NodeIndex, NodeSpec};
use crate::playback::RigRef;
use crate::pool::{HierarchicalPosePool, KeyPoseEntry, PoseIndex};
use crate::pose::{Channels, EulerOrder, SpatialPose};
use crate::servo::{Direction, RotationAxis, ServoMap, ServoSpec};

/// Number of joints.
pub const NODE_COUNT: usize = 32;
/// Number of hierarchical poses: the base pose and three key poses.
pub const POSE_COUNT: usize = 4;
/// The Euler order of every rotation.
pub const EULER_ORDER: EulerOrder = EulerOrder::Xyz;

/// Joint names and parents, in depth order (the reference's array order).
pub const JOINTS: [NodeSpec<'static>; NODE_COUNT] = [
    NodeSpec::root("root"),
    NodeSpec::child("spine_lower", 0),
    NodeSpec::child("spine_mid", 1),
    NodeSpec::child("spine_upper", 2),
    NodeSpec::child("neck", 3),
    NodeSpec::child("head", 4),
    NodeSpec::child("clavicle", 3),
    NodeSpec::child("shoulderblade_r", 6),
    NodeSpec::child("shoulder_r", 7),
    NodeSpec::child("elbow_r", 8),
    NodeSpec::child("forearm_r", 9),
    NodeSpec::child("wrist_r", 10),
    NodeSpec::child("hand_r", 11),
    NodeSpec::child("shoulderblade_l", 6),
    NodeSpec::child("shoulder_l", 13),
    NodeSpec::child("elbow_l", 14),
    NodeSpec::child("forearm_l", 15),
    NodeSpec::child("wrist_l", 16),
    NodeSpec::child("hand_l", 17),
    NodeSpec::child("pelvis", 0),
    NodeSpec::child("hip_r", 19),
    NodeSpec::child("knee_r", 20),
    NodeSpec::child("shin_r", 21),
    NodeSpec::child("ankle_r", 22),
    NodeSpec::child("foot_r", 23),
    NodeSpec::child("toe_r", 24),
    NodeSpec::child("hip_l", 19),
    NodeSpec::child("knee_l", 26),
    NodeSpec::child("shin_l", 27),
    NodeSpec::child("ankle_l", 28),
    NodeSpec::child("foot_l", 29),
    NodeSpec::child("toe_l", 30),
];

const fn bp(rotation_deg: [f32; 3], translation: [f32; 3]) -> SpatialPose {
    SpatialPose::new(rotation_deg, [1.0; 3], translation)
}

/// The base pose of every joint (rotation in degrees, translation), from the reference table.
pub const BASE_POSE: [SpatialPose; NODE_COUNT] = [
    bp([0.0, 0.0, 0.0], [0.0, 0.0, 3.6]),
    bp([0.0, -90.0, -5.0], [0.0, -0.1, 0.1]),
    bp([0.0, 0.0, 10.0], [2.0, 0.0, 0.0]),
    bp([0.0, 0.0, -5.0], [2.0, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [0.5, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [0.5, 0.0, 0.0]),
    bp([0.0, 90.0, 0.0], [-0.1, 0.1, 0.0]),
    bp([0.0, 0.0, 0.0], [0.5, -0.1, -0.5]),
    bp([0.0, 30.0, -10.0], [0.5, 0.0, 0.5]),
    bp([0.0, 0.0, 20.0], [2.0, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
    bp([0.0, 0.0, -10.0], [1.0, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [0.5, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [-0.5, -0.1, -0.5]),
    bp([0.0, -30.0, 10.0], [-0.5, 0.0, 0.5]),
    bp([0.0, 0.0, -20.0], [-2.0, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
    bp([0.0, 0.0, 10.0], [-1.0, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [-0.5, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [0.0, 0.0, -0.1]),
    bp([0.0, 90.0, 10.0], [1.0, -0.1, 0.5]),
    bp([0.0, 0.0, -20.0], [2.0, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
    bp([0.0, 0.0, 90.0], [1.0, 0.0, 0.0]),
    bp([0.0, 0.0, 10.0], [0.5, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [0.2, 0.0, 0.0]),
    bp([0.0, -90.0, -10.0], [-1.0, -0.1, 0.5]),
    bp([0.0, 0.0, 20.0], [-2.0, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
    bp([0.0, 0.0, -90.0], [-1.0, 0.0, 0.0]),
    bp([0.0, 0.0, -10.0], [-0.5, 0.0, 0.0]),
    bp([0.0, 0.0, 0.0], [-0.2, 0.0, 0.0]),
];

const R: Channels = Channels::ROTATE_XYZ;
const N: Channels = Channels::NONE;

/// What each joint's key poses animate, from the reference table.
pub const CHANNELS: [Channels; NODE_COUNT] = [
    Channels::ALL,          // root
    R,                      // spine_lower
    R,                      // spine_mid
    R,                      // spine_upper
    R,                      // neck
    N,                      // head
    N,                      // clavicle
    Channels::TRANSLATE_YZ, // shoulderblade_r
    R,                      // shoulder_r
    Channels::ROTATE_Z,     // elbow_r
    Channels::ROTATE_X,     // forearm_r
    R,                      // wrist_r
    N,                      // hand_r
    Channels::TRANSLATE_YZ, // shoulderblade_l
    R,                      // shoulder_l
    Channels::ROTATE_Z,     // elbow_l
    Channels::ROTATE_X,     // forearm_l
    R,                      // wrist_l
    N,                      // hand_l
    N,                      // pelvis
    R,                      // hip_r
    Channels::ROTATE_Z,     // knee_r
    Channels::ROTATE_X,     // shin_r
    R,                      // ankle_r
    Channels::ROTATE_Z,     // foot_r
    N,                      // toe_r
    R,                      // hip_l
    Channels::ROTATE_Z,     // knee_l
    Channels::ROTATE_X,     // shin_l
    R,                      // ankle_l
    Channels::ROTATE_Z,     // foot_l
    N,                      // toe_l
];

/// Key pose 1: both arms raised at the shoulders (about each shoulder's y axis, which lifts
/// the arm towards +z) with the elbows bent.
pub const ARMS_RAISED: [KeyPoseEntry; 4] = [
    rot(8, [0.0, -60.0, 0.0]),
    rot(9, [0.0, 0.0, 60.0]),
    rot(14, [0.0, 60.0, 0.0]),
    rot(15, [0.0, 0.0, -60.0]),
];

/// Key pose 2: a knee bend: thighs forward at the hips, knees back, ankles keeping the feet flat.
pub const KNEE_BEND: [KeyPoseEntry; 6] = [
    rot(20, [0.0, 0.0, 30.0]),
    rot(21, [0.0, 0.0, -60.0]),
    rot(23, [0.0, 0.0, 30.0]),
    rot(26, [0.0, 0.0, -30.0]),
    rot(27, [0.0, 0.0, 60.0]),
    rot(29, [0.0, 0.0, -30.0]),
];

/// Key pose 3: the root steps forward and turns 30 degrees, the right leg reaching forward.
pub const STEP_TURN: [KeyPoseEntry; 3] = [
    KeyPoseEntry {
        node: 0,
        pose: SpatialPose::new([0.0, 0.0, 30.0], [1.0; 3], [0.0, 0.6, -0.1]),
    },
    rot(20, [0.0, 0.0, 25.0]),
    rot(21, [0.0, 0.0, -25.0]),
];

/// The key poses by name, in pool order (pose 1, 2, 3).
pub const KEY_POSES: [NamedKeyPose; POSE_COUNT - 1] = [
    NamedKeyPose {
        name: "arms_raised",
        entries: &ARMS_RAISED,
    },
    NamedKeyPose {
        name: "knee_bend",
        entries: &KNEE_BEND,
    },
    NamedKeyPose {
        name: "step_turn",
        entries: &STEP_TURN,
    },
];

/// The humanoid's hierarchy, built at compile time.
pub static HIERARCHY: Hierarchy<NODE_COUNT> = match Hierarchy::from_specs(&JOINTS) {
    Ok(h) => h,
    Err(_) => panic!("the built-in humanoid hierarchy is invalid"),
};

/// The humanoid's pose pool (base pose and three key poses), built at compile time.
pub static POOL: HierarchicalPosePool<'static, NODE_COUNT, POSE_COUNT> =
    match HierarchicalPosePool::from_tables(
        &HIERARCHY,
        EULER_ORDER,
        &CHANNELS,
        &BASE_POSE,
        &super::key_entries(&KEY_POSES),
    ) {
        Ok(p) => p,
        Err(_) => panic!("the built-in humanoid pose pool is invalid"),
    };

/// Model number of the XL330-M288, the humanoid's servo.
pub const SERVO_MODEL_NUMBER: ModelNumber = ModelNumber(1200);

/// Number of servos: one per animated rotation channel of every joint but the root (whose
/// rotation turns the whole figure, not a servo).
pub const SERVO_COUNT: usize = count_servos();

const fn count_servos() -> usize {
    let mut n = 0;
    let mut node = 1;
    while node < NODE_COUNT {
        let mut axis = 0;
        while axis < 3 {
            if CHANNELS[node].0 & (1 << axis) != 0 {
                n += 1;
            }
            axis += 1;
        }
        node += 1;
    }
    n
}

/// How far each servo may turn either side of its joint's base angle, degrees.
pub const SERVO_TRAVEL_DEG: f32 = 90.0;

/// The servo map: IDs 1.. in joint order, then x, y, z within a joint. Each servo sits at
/// tick 2048 in the base pose and may travel ±90 degrees from it.
pub const SERVOS: [ServoSpec; SERVO_COUNT] = build_servos();

const fn spec(id: u8, node: usize, axis: usize, base_deg: f32) -> ServoSpec {
    let id = match ServoId::new(id) {
        Some(i) => i,
        None => panic!("too many humanoid servos"),
    };
    let axis = match axis {
        0 => RotationAxis::X,
        1 => RotationAxis::Y,
        _ => RotationAxis::Z,
    };
    match ServoSpec::new(
        id,
        SERVO_MODEL_NUMBER,
        NodeIndex(node as u16),
        axis,
        Direction::Normal,
        base_deg - 180.0,
        base_deg - SERVO_TRAVEL_DEG,
        base_deg + SERVO_TRAVEL_DEG,
    ) {
        Ok(s) => s,
        Err(_) => panic!("a built-in humanoid servo is invalid"),
    }
}

const fn build_servos() -> [ServoSpec; SERVO_COUNT] {
    let mut out = [spec(1, 0, 0, 0.0); SERVO_COUNT];
    let mut n = 0;
    let mut node = 1;
    while node < NODE_COUNT {
        let mut axis = 0;
        while axis < 3 {
            if CHANNELS[node].0 & (1 << axis) != 0 {
                out[n] = spec(n as u8 + 1, node, axis, BASE_POSE[node].rotation_deg[axis]);
                n += 1;
            }
            axis += 1;
        }
        node += 1;
    }
    out
}

/// The servo map, built at compile time.
pub static SERVO_MAP: ServoMap<SERVO_COUNT> = match ServoMap::from_specs(&SERVOS, NODE_COUNT) {
    Ok(m) => m,
    Err(_) => panic!("the built-in humanoid servo map is invalid"),
};

/// The most a goal moves per frame, ticks: `max_step_ticks` of `rigs/humanoid.toml`.
pub const MAX_STEP_TICKS: u32 = 50;

/// One keyframe per key pose, a second each (the lab's clip).
pub const KEYFRAMES: [KeyframeSpec; 3] = [
    KeyframeSpec::new(1.0, PoseIndex(1)),
    KeyframeSpec::new(1.0, PoseIndex(2)),
    KeyframeSpec::new(1.0, PoseIndex(3)),
];

/// The humanoid's keyframes, built at compile time.
pub static KEYFRAME_POOL: KeyframePool<3> = match KeyframePool::from_specs(&KEYFRAMES) {
    Ok(k) => k,
    Err(_) => panic!("the built-in humanoid keyframes are invalid"),
};

/// The clip "key_poses": the three key poses in a loop.
pub const CLIPS: [ClipSpec<'static>; 1] = [ClipSpec::new(
    "key_poses",
    KeyframeIndex(0),
    KeyframeIndex(2),
)];

/// The humanoid's clips, built at compile time.
pub static CLIP_POOL: ClipPool<'static, 3, 1> = match ClipPool::from_specs(&KEYFRAME_POOL, &CLIPS) {
    Ok(c) => c,
    Err(_) => panic!("the built-in humanoid clips are invalid"),
};

/// Everything playback reads of the humanoid.
pub static RIG: RigRef<'static, NODE_COUNT, POSE_COUNT, 3, 1, SERVO_COUNT> = RigRef {
    pool: &POOL,
    clips: &CLIP_POOL,
    servos: &SERVO_MAP,
    max_step_ticks: Some(MAX_STEP_TICKS),
};
