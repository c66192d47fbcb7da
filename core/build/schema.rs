//! The rig file's shape as serde reads it: the host's rig-file format (`host/src/rig.rs`),
//! restricted to what built-in rigs use. Every struct denies unknown fields, so a key this
//! script does not understand stops the build instead of being skipped; what the values
//! mean is [`check`](crate::check)'s business.

use serde::Deserialize;
use std::collections::BTreeMap;

/// Three numbers, exactly: serde would take the first three of a longer array and drop the
/// rest, which the host's loader refuses.
#[derive(Clone, Copy, Deserialize)]
#[serde(try_from = "Vec<f64>")]
pub(crate) struct Triple(pub(crate) [f64; 3]);

impl TryFrom<Vec<f64>> for Triple {
    type Error = String;

    fn try_from(v: Vec<f64>) -> Result<Triple, String> {
        match v[..] {
            [a, b, c] => Ok(Triple([a, b, c])),
            _ => Err(format!("3 numbers expected, found {}", v.len())),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RigFile {
    pub(crate) name: String,
    pub(crate) euler_order: Option<String>,
    pub(crate) angle_unit: Option<String>,
    pub(crate) bus: Option<Bus>,
    pub(crate) joints: Vec<Joint>,
    #[serde(default)]
    pub(crate) key_poses: Vec<KeyPose>,
    #[serde(default)]
    pub(crate) clips: Vec<Clip>,
    #[serde(default)]
    pub(crate) servos: Vec<Servo>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Bus {
    pub(crate) baud: Option<i64>,
    pub(crate) max_step_ticks: Option<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Joint {
    pub(crate) name: String,
    pub(crate) parent: Option<String>,
    pub(crate) rotate: Option<Triple>,
    pub(crate) scale: Option<Triple>,
    pub(crate) translate: Option<Triple>,
    #[serde(default)]
    pub(crate) channels: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct KeyPose {
    pub(crate) name: String,
    #[serde(default)]
    pub(crate) joints: BTreeMap<String, Delta>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Delta {
    pub(crate) rotate: Option<Triple>,
    pub(crate) scale: Option<Triple>,
    pub(crate) translate: Option<Triple>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Clip {
    pub(crate) name: String,
    pub(crate) keyframes: Vec<Keyframe>,
    pub(crate) forward: Option<String>,
    pub(crate) reverse: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Keyframe {
    pub(crate) pose: String,
    pub(crate) duration: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Servo {
    pub(crate) id: i64,
    pub(crate) model: String,
    pub(crate) joint: String,
    pub(crate) channel: String,
    pub(crate) direction: Option<String>,
    pub(crate) zero_tick_angle: f64,
    pub(crate) min: f64,
    pub(crate) max: f64,
}
