//! `--angles`: channel values set by hand on the command line, so that any configuration of a
//! rig can be posed and checked (`pose`, `render`) or reached from (`reach`). One function
//! reads them ([`parse`]), one puts them into a sample pose ([`apply`]), one names them
//! ([`describe`]); nothing else here.
//!
//! An item is `JOINT=VALUE` for a joint with one channel, or `JOINT.CHANNEL=VALUE` for any
//! (`joint2=30`, `joint2.rotate_y=30`), items separated by commas, within one argument or
//! across several. A value is what a key pose would hold on that channel: a delta over the
//! base pose, in the rig's angle unit for rotations, its length unit for translations, a
//! factor for scales. Refused, with the item and what would do: an unknown joint or
//! channel, a channel the joint does not animate, a bare `JOINT=` on a joint with several
//! channels, a channel given twice, a value that is not a finite number or is beyond what a
//! rig file takes.

use crate::rig::{number, Rig};
use armature_core::hierarchy::NodeIndex;
use armature_core::pose::{Channels, SpatialPose};

/// The channels an item may name: one axis each, in the order messages list them.
const CHANNELS: [(&str, Channels); 9] = [
    ("rotate_x", Channels::ROTATE_X),
    ("rotate_y", Channels::ROTATE_Y),
    ("rotate_z", Channels::ROTATE_Z),
    ("translate_x", Channels::TRANSLATE_X),
    ("translate_y", Channels::TRANSLATE_Y),
    ("translate_z", Channels::TRANSLATE_Z),
    ("scale_x", Channels::SCALE_X),
    ("scale_y", Channels::SCALE_Y),
    ("scale_z", Channels::SCALE_Z),
];

/// Largest angle taken, degrees once converted: a hundred turns.
pub const MAX_ANGLE_DEG: f64 = 36_000.0;
/// Largest translation taken, in the rig's length unit.
pub const MAX_TRANSLATE: f64 = 10_000.0;
/// Least and largest magnitude of a scale taken.
pub const SCALE_RANGE: (f64, f64) = (0.001, 1_000.0);

/// One value set by hand.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelValue {
    /// The joint.
    pub joint: NodeIndex,
    /// One single-axis channel the joint animates.
    pub channel: Channels,
    /// The value, in the rig's units (angle unit, length unit, or a factor).
    pub value: f64,
}

/// An item that cannot be used; bad input (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("--angles {item}: {why}")]
pub struct AnglesError {
    /// The item as given.
    pub item: String,
    /// What is wrong, and what would do.
    pub why: String,
}

fn name_of(channel: Channels) -> &'static str {
    CHANNELS
        .iter()
        .find(|(_, c)| *c == channel)
        .map_or("?", |(n, _)| *n)
}

/// The single-axis channels of `channels`, by name.
fn names_in(channels: Channels) -> Vec<&'static str> {
    CHANNELS
        .iter()
        .filter(|(_, c)| channels.contains(*c))
        .map(|(n, _)| *n)
        .collect()
}

/// Reads every item of `texts`, in order.
pub fn parse(rig: &Rig, texts: &[String]) -> Result<Vec<ChannelValue>, AnglesError> {
    let mut out: Vec<ChannelValue> = Vec::new();
    for text in texts {
        for raw in text.split(',') {
            let item = raw.trim();
            let bad = |why: String| AnglesError {
                item: if item.is_empty() {
                    text.clone()
                } else {
                    item.to_string()
                },
                why,
            };
            if item.is_empty() {
                return Err(bad(
                    "an empty item (give JOINT=VALUE or JOINT.CHANNEL=VALUE, \
                                separated by commas)"
                        .into(),
                ));
            }
            let Some((lhs, value)) = item.split_once('=') else {
                return Err(bad(
                    "give JOINT=VALUE or JOINT.CHANNEL=VALUE (e.g. joint2=30 or joint2.rotate_y=30)"
                        .into(),
                ));
            };
            let (lhs, value) = (lhs.trim(), value.trim());
            let v = one(rig, lhs, value).map_err(bad)?;
            if out
                .iter()
                .any(|o| o.joint == v.joint && o.channel == v.channel)
            {
                let joint = rig.hierarchy.node(v.joint).map_or("?", |n| n.name.as_str());
                return Err(bad(format!(
                    "{} of joint '{joint}' is given twice",
                    name_of(v.channel)
                )));
            }
            out.push(v);
        }
    }
    Ok(out)
}

/// One item, `lhs=value`.
fn one(rig: &Rig, lhs: &str, value: &str) -> Result<ChannelValue, String> {
    // A joint's own name first, so that a name with a dot in it still works; else the text
    // after the last dot names the channel.
    let (joint, named) = match rig.hierarchy.index_of(lhs) {
        Some(j) => (j, None),
        None => match lhs
            .rsplit_once('.')
            .and_then(|(j, c)| Some((rig.hierarchy.index_of(j)?, c)))
        {
            Some((j, c)) => (j, Some(c)),
            None => {
                return Err(format!(
                    "the rig has no joint '{lhs}' (its joints: {})",
                    rig.joint_names().join(", ")
                ))
            }
        },
    };
    let jname = rig.hierarchy.node(joint).map_or("?", |n| n.name.as_str());
    let has = rig.pool.channels(joint);
    let channel = match named {
        Some(c) => {
            let (_, flag) = CHANNELS.iter().find(|(n, _)| *n == c).ok_or_else(|| {
                format!(
                    "unknown channel '{c}' (one of {}; one axis at a time)",
                    CHANNELS.map(|(n, _)| n).join(", ")
                )
            })?;
            if !has.contains(*flag) {
                return Err(format!(
                    "joint '{jname}' does not animate {c} (its channels: {has})"
                ));
            }
            *flag
        }
        None => match names_in(has).as_slice() {
            [] => {
                return Err(format!(
                    "joint '{jname}' has no channels: there is nothing to set"
                ))
            }
            [only] => CHANNELS
                .iter()
                .find(|(n, _)| n == only)
                .map_or(Channels::NONE, |(_, c)| *c),
            many => {
                return Err(format!(
                    "joint '{jname}' animates {}: say which, as in {jname}.{}={value}",
                    many.join(", "),
                    many[0]
                ))
            }
        },
    };
    let v = value
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("'{value}' is not a finite number"))?;
    let unit = rig.angle_unit;
    let (ok, range) = if Channels::ROTATE_XYZ.contains(channel) {
        (
            unit.to_degrees(v).abs() <= MAX_ANGLE_DEG,
            format!(
                "an angle within ±{} {}",
                number(unit.from_degrees(MAX_ANGLE_DEG)),
                unit.name()
            ),
        )
    } else if Channels::TRANSLATE_XYZ.contains(channel) {
        (
            v.abs() <= MAX_TRANSLATE,
            format!("a translation within ±{}", number(MAX_TRANSLATE)),
        )
    } else {
        (
            (SCALE_RANGE.0..=SCALE_RANGE.1).contains(&v.abs()),
            format!(
                "a scale of magnitude {} to {}",
                number(SCALE_RANGE.0),
                number(SCALE_RANGE.1)
            ),
        )
    };
    if !ok {
        return Err(format!("{} is out of range (give {range})", number(v)));
    }
    Ok(ChannelValue {
        joint,
        channel,
        value: v,
    })
}

/// Sets the values in a sample pose (indexed by joint; deltas over the base pose), in
/// core's units: a rotation in degrees, whatever the rig's unit.
pub fn apply(rig: &Rig, values: &[ChannelValue], sample: &mut [SpatialPose]) {
    for v in values {
        let Some(pose) = sample.get_mut(v.joint.get()) else {
            continue;
        };
        for axis in 0..3 {
            // Checked in range when parsed, so each fits an f32.
            if v.channel == Channels::rotate_axis(axis) {
                pose.rotation_deg[axis] = rig.angle_unit.to_degrees(v.value) as f32;
            } else if v.channel == Channels(0x100 << axis) {
                pose.translation[axis] = v.value as f32;
            } else if v.channel == Channels(0x010 << axis) {
                pose.scale[axis] = v.value as f32;
            }
        }
    }
}

/// The values as `joint.channel=value` items, for titles and messages.
pub fn describe(rig: &Rig, values: &[ChannelValue]) -> String {
    values
        .iter()
        .map(|v| {
            let joint = rig.hierarchy.node(v.joint).map_or("?", |n| n.name.as_str());
            format!("{joint}.{}={}", name_of(v.channel), number(v.value))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn arm() -> Rig {
        Rig::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../rigs/openmanipulator-x.toml"))
            .unwrap()
    }

    fn texts(s: &[&str]) -> Vec<String> {
        s.iter().map(|t| t.to_string()).collect()
    }

    #[test]
    fn items_name_joints_and_channels() {
        let rig = arm();
        let v = parse(
            &rig,
            &texts(&["joint2=30, joint3.rotate_y=-12.5", "gripper=5"]),
        )
        .unwrap();
        assert_eq!(
            v,
            [
                ChannelValue {
                    joint: NodeIndex(1),
                    channel: Channels::ROTATE_Y,
                    value: 30.0
                },
                ChannelValue {
                    joint: NodeIndex(2),
                    channel: Channels::ROTATE_Y,
                    value: -12.5
                },
                ChannelValue {
                    joint: NodeIndex(4),
                    channel: Channels::ROTATE_X,
                    value: 5.0
                },
            ]
        );
        assert_eq!(
            describe(&rig, &v),
            "joint2.rotate_y=30, joint3.rotate_y=-12.5, gripper.rotate_x=5"
        );
        let mut sample = [SpatialPose::IDENTITY; 5];
        apply(&rig, &v, &mut sample);
        assert_eq!(sample[1].rotation_deg, [0.0, 30.0, 0.0]);
        assert_eq!(sample[4].rotation_deg, [5.0, 0.0, 0.0]);
        assert_eq!(sample[0], SpatialPose::IDENTITY);
    }

    #[test]
    fn what_cannot_be_set_is_refused_with_the_item() {
        let rig = arm();
        let err = |s: &str| parse(&rig, &texts(&[s])).unwrap_err().to_string();
        assert!(err("elbow=3").contains("no joint 'elbow' (its joints: joint1,"));
        assert!(err("joint2.rotate_x=3").contains("does not animate rotate_x"));
        assert!(err("joint2.rotate_xy=3").contains("unknown channel 'rotate_xy'"));
        assert!(err("joint2=abc").contains("'abc' is not a finite number"));
        assert!(err("joint2=inf").contains("not a finite number"));
        assert!(err("joint2=NaN").contains("not a finite number"));
        assert!(err("joint2=1e300").contains("1e300 is out of range"));
        assert!(err("joint2=36001").contains("out of range (give an angle within ±36000 deg)"));
        assert!(err("joint2=1,,joint3=2").contains("an empty item"));
        assert!(err("joint2").contains("give JOINT=VALUE"));
        assert!(
            err("joint2=1,joint2.rotate_y=2").contains("rotate_y of joint 'joint2' is given twice")
        );
        assert!(err("").contains("an empty item"));
    }

    #[test]
    fn a_joint_with_several_channels_needs_one_named() {
        let rig = Rig::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../rigs/humanoid.toml"))
            .unwrap();
        let err = parse(&rig, &texts(&["spine_mid=10"]))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(
                "animates rotate_x, rotate_y, rotate_z: say which, as in spine_mid.rotate_x=10"
            ),
            "{err}"
        );
        assert!(parse(&rig, &texts(&["spine_mid.rotate_z=10"])).is_ok());
        let err = parse(&rig, &texts(&["head=1"])).unwrap_err().to_string();
        assert!(err.contains("has no channels"), "{err}");
        // Translations in the rig's length unit, scales as factors, each within range.
        assert!(parse(&rig, &texts(&["root.translate_z=1.5", "root.scale_x=2"])).is_ok());
        let err = parse(&rig, &texts(&["root.scale_x=0"]))
            .unwrap_err()
            .to_string();
        assert!(err.contains("a scale of magnitude 0.001 to 1000"), "{err}");
    }
}
