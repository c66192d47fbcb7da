//! The rig once checked, in core's terms: poses as the f32 tables core holds, joints and
//! servos by index, terminus actions as the Rust they become. [`check`](crate::check)
//! builds a [`Rig`] and [`emit`](crate::emit) writes it out, so the names both need (the
//! base pose's, a key pose's table) are decided here, once.

/// Rotation (degrees), scale and translation, as the host's loader casts them.
#[derive(Clone, Copy, PartialEq)]
pub(crate) struct Pose(pub(crate) [[f32; 3]; 3]);

pub(crate) const IDENTITY: Pose = Pose([[0.0; 3], [1.0; 3], [0.0; 3]]);

pub(crate) struct Channels {
    pub(crate) bits: u16,
    /// The `Channels` expression, from the names the file gives.
    pub(crate) expr: String,
}

pub(crate) struct ServoOut {
    pub(crate) id: u8,
    pub(crate) joint: usize,
    pub(crate) axis: &'static str,
    pub(crate) direction: &'static str,
    pub(crate) zero: f32,
    pub(crate) min: f32,
    pub(crate) max: f32,
}

pub(crate) struct ClipOut {
    pub(crate) name: String,
    pub(crate) first: usize,
    pub(crate) last: usize,
    pub(crate) forward: String,
    pub(crate) reverse: String,
}

pub(crate) struct Rig {
    pub(crate) name: String,
    pub(crate) euler_order: &'static str,
    pub(crate) joints: Vec<(String, Option<usize>)>,
    pub(crate) channels: Vec<Channels>,
    pub(crate) base: Vec<Pose>,
    /// Name, and the (node, delta) entries in node order.
    pub(crate) key_poses: Vec<(String, Vec<(usize, Pose)>)>,
    /// Duration and pose index, clip after clip.
    pub(crate) keyframes: Vec<(f32, usize)>,
    pub(crate) clips: Vec<ClipOut>,
    pub(crate) model: String,
    pub(crate) servos: Vec<ServoOut>,
    pub(crate) baud: u32,
    pub(crate) max_step_ticks: u32,
}

/// Names of the generated items, which a key pose's table must not take.
const ITEMS: [&str; 22] = [
    "NODE_COUNT",
    "POSE_COUNT",
    "EULER_ORDER",
    "JOINTS",
    "BASE_POSE",
    "CHANNELS",
    "KEY_POSES",
    "HIERARCHY",
    "POOL",
    "SERVO_MODEL_NUMBER",
    "BAUD_RATE",
    "SERVO_COUNT",
    "SERVOS",
    "SERVO_MAP",
    "MAX_STEP_TICKS",
    "KEYFRAME_COUNT",
    "KEYFRAMES",
    "KEYFRAME_POOL",
    "CLIP_COUNT",
    "CLIPS",
    "CLIP_POOL",
    "RIG",
];

pub(crate) const BASE_POSE_NAME: &str = "base";

/// An UPPER_SNAKE item name for a key pose's table, if its name makes one.
pub(crate) fn table_name(pose: &str) -> Option<String> {
    let ok = pose.starts_with(|c: char| c.is_ascii_lowercase())
        && pose
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    let upper = pose.to_ascii_uppercase();
    (ok && !ITEMS.contains(&upper.as_str())).then_some(upper)
}
