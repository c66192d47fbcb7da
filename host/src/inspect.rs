//! `armature pose`: one run of the four-phase update, reported joint by joint (sample,
//! local and object space) and servo by servo (angle and goal ticks), as a table for people
//! or as one JSON object for scripts. The JSON shape is documented in the README and kept
//! stable. [`report`] describes any hierarchy state so (`reach` prints its answer with it).

use crate::rig::{Rig, MAX_JOINTS};
use armature_core::clip::ClipController;
use armature_core::pool::PoseIndex;
use armature_core::pose::SpatialPose;
use armature_core::state::{HierarchyState, Interpolation, InterpolationMode};
use serde::Serialize;
use std::fmt::Write as _;

/// Which pose to compute.
#[derive(Clone, Debug, PartialEq)]
pub enum PoseChoice {
    /// A key pose by index (0 is the base pose).
    Key(PoseIndex),
    /// A clip at a time, with an interpolation mode.
    Clip {
        /// The clip's name.
        name: String,
        /// Clip time, seconds.
        time_s: f64,
        /// Step or lerp.
        mode: InterpolationMode,
    },
    /// Another choice with some channel values set by hand (`--angles`, [`crate::angles`]).
    Set {
        /// The pose the values are set on.
        on: Box<PoseChoice>,
        /// The values, set in order.
        values: Vec<crate::angles::ChannelValue>,
    },
}

/// Rotation, scale and translation of a spatial pose (angles in the rig's unit).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Trs {
    /// Euler angles about x, y, z.
    pub rotate: [f64; 3],
    /// Scale along x, y, z.
    pub scale: [f64; 3],
    /// Translation along x, y, z.
    pub translate: [f64; 3],
}

/// A local-space pose: the description and its matrix.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LocalReport {
    /// Euler angles about x, y, z.
    pub rotate: [f64; 3],
    /// Scale along x, y, z.
    pub scale: [f64; 3],
    /// Translation along x, y, z.
    pub translate: [f64; 3],
    /// The 4x4 matrix, column-major.
    pub matrix: [f64; 16],
}

/// An object-space pose.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectReport {
    /// The 4x4 matrix, column-major.
    pub matrix: [f64; 16],
    /// The joint's position (the matrix's translation).
    pub position: [f64; 3],
}

/// One joint.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointReport {
    /// Index in the hierarchy.
    pub index: usize,
    /// Name.
    pub name: String,
    /// Parent index, or null for a root.
    pub parent: Option<usize>,
    /// The sample pose (the interpolated key pose, a delta from the base pose).
    pub sample: Trs,
    /// The local-space pose.
    pub local: LocalReport,
    /// The object-space pose.
    pub object: ObjectReport,
}

/// One servo.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ServoReport {
    /// Bus ID.
    pub id: u8,
    /// The joint it follows.
    pub joint: String,
    /// The rotation channel ("rotate_z" ...).
    pub channel: String,
    /// The joint angle on that channel, in the rig's unit.
    pub angle: f64,
    /// The goal, clamped to the joint limits; `null` when the angle has none (NaN or
    /// infinite).
    pub goal_ticks: Option<i32>,
}

/// The whole report; serialises to the `--json` object.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PoseReport {
    /// The rig's name.
    pub rig: String,
    /// Its Euler order ("xyz" ...).
    pub euler_order: String,
    /// The unit of every angle in this report ("deg" or "rad").
    pub angle_unit: String,
    /// Every joint in hierarchy order.
    pub joints: Vec<JointReport>,
    /// Every servo in rig order.
    pub servos: Vec<ServoReport>,
}

/// Why a pose could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PoseError {
    /// The key pose does not exist.
    #[error("unknown key pose '{0}' (known: {1})")]
    UnknownKey(String, String),
    /// The clip does not exist.
    #[error("unknown clip '{0}' (known: {1})")]
    UnknownClip(String, String),
    /// The time is not usable.
    #[error("clip time {} s is out of range (give seconds within ±{})", crate::rig::number(*.0), crate::cli::MAX_TIME_S)]
    BadTime(f64),
    /// The clip controller refused (cannot happen for a checked time).
    #[error("clip controller")]
    Clip(#[from] armature_core::clip::ClipError),
    /// The hierarchy update failed (cannot happen for a loaded rig).
    #[error("four-phase update")]
    State(#[from] armature_core::state::StateError),
}

/// Resolves a key pose given by name or by index.
pub fn resolve_key(rig: &Rig, key: &str) -> Result<PoseIndex, PoseError> {
    if let Some(i) = rig.pose_index(key) {
        return Ok(i);
    }
    match key.parse::<u16>() {
        Ok(i) if usize::from(i) < rig.pose_names.len() => Ok(PoseIndex(i)),
        _ => Err(PoseError::UnknownKey(
            key.to_string(),
            rig.pose_names.join(", "),
        )),
    }
}

/// The f64 with the same shortest decimal form as `v`, so that 0.012f32 reads as 0.012 and
/// not 0.012000000104308128 in the JSON.
fn decimal(v: f32) -> f64 {
    v.to_string().parse().unwrap_or(f64::from(v))
}

fn f64s<const K: usize>(v: [f32; K]) -> [f64; K] {
    v.map(decimal)
}

/// Every servo's angle and goal for a local-space pose (indexed by joint). A joint the pose
/// lacks, or a non-finite angle, has no goal: `null` in the JSON, `-` in the table.
pub fn servo_reports(rig: &Rig, local: &[SpatialPose]) -> Vec<ServoReport> {
    let unit = rig.angle_unit;
    rig.servos()
        .map(|s| {
            let angle_deg = local
                .get(s.spec.joint().get())
                .map_or(f32::NAN, |p| s.spec.angle_of(p));
            ServoReport {
                id: s.id().get(),
                joint: s.joint_name.to_string(),
                channel: s.spec.axis().channel_name().to_string(),
                angle: unit.from_degrees(decimal(angle_deg)),
                goal_ticks: s.spec.goal_ticks(angle_deg).map(|t| t.0),
            }
        })
        .collect()
}

/// Runs the four-phase update for `choice` and reports it.
pub fn compute(
    rig: &Rig,
    choice: &PoseChoice,
) -> Result<(PoseReport, HierarchyState<'static, MAX_JOINTS>), PoseError> {
    let state = state_for(rig, choice)?;
    Ok((report(rig, &state), state))
}

/// The hierarchy state of `choice`, every phase run.
pub fn state_for(
    rig: &Rig,
    choice: &PoseChoice,
) -> Result<HierarchyState<'static, MAX_JOINTS>, PoseError> {
    let mut state = HierarchyState::new(rig.hierarchy);
    let how = match choice {
        PoseChoice::Key(k) => Interpolation::Step(*k),
        PoseChoice::Clip { name, time_s, mode } => {
            if !(time_s.is_finite() && time_s.abs() <= crate::cli::MAX_TIME_S) {
                return Err(PoseError::BadTime(*time_s));
            }
            let clip = rig
                .clip_index(name)
                .ok_or_else(|| PoseError::UnknownClip(name.clone(), rig.clip_names().join(", ")))?;
            let mut c = ClipController::new("pose", &rig.clips, clip)?;
            c.update(*time_s as f32)?;
            c.interpolation(*mode)
        }
        PoseChoice::Set { on, values } => {
            // The values replace the sample's on their channels, as a key pose would hold
            // them; the phases after interpolation run again.
            let mut state = state_for(rig, on)?;
            crate::angles::apply(rig, values, state.sample_mut().spatial_poses);
            state.concat(&rig.pool)?;
            state.convert(rig.pool.euler_order());
            state.forward_kinematics();
            return Ok(state);
        }
    };
    state.update(&rig.pool, how)?;
    Ok(state)
}

/// The report of a hierarchy state of `rig` (every phase run).
pub fn report(rig: &Rig, state: &HierarchyState<'_, MAX_JOINTS>) -> PoseReport {
    let unit = rig.angle_unit;
    let angles = |v: [f32; 3]| v.map(|d| unit.from_degrees(decimal(d)));
    let trs = |p: &SpatialPose| Trs {
        rotate: angles(p.rotation_deg),
        scale: f64s(p.scale),
        translate: f64s(p.translation),
    };
    let joints = rig
        .hierarchy
        .nodes()
        .iter()
        .enumerate()
        .map(|(i, node)| {
            let sample = &state.sample().spatial_poses[i];
            let local = &state.local().spatial_poses[i];
            let object = &state.object().spatial_poses[i];
            JointReport {
                index: i,
                name: node.name.as_str().to_string(),
                parent: node.parent.map(|p| p.get()),
                sample: trs(sample),
                local: LocalReport {
                    rotate: angles(local.rotation_deg),
                    scale: f64s(local.scale),
                    translate: f64s(local.translation),
                    matrix: f64s(local.transform.m),
                },
                object: ObjectReport {
                    matrix: f64s(object.transform.m),
                    position: f64s(object.transform.translation()),
                },
            }
        })
        .collect();
    let servos = servo_reports(rig, state.local().spatial_poses);
    PoseReport {
        rig: rig.name.clone(),
        euler_order: rig.pool.euler_order().name().to_string(),
        angle_unit: unit.name().to_string(),
        joints,
        servos,
    }
}

fn v3(v: &[f64; 3]) -> String {
    format!("{:>8.3} {:>8.3} {:>8.3}", v[0], v[1], v[2])
}

/// The report as a readable table.
pub fn table(report: &PoseReport) -> String {
    let mut out = String::new();
    let u = &report.angle_unit;
    let _ = writeln!(
        out,
        "rig {} (Euler order {}, angles in {u})",
        report.rig, report.euler_order
    );
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{:>3} {:<16} {:>6}  {:<26}  {:<26}  {:<26}  {:<26}",
        "#",
        "joint",
        "parent",
        "sample rotate",
        "local rotate",
        "local translate",
        "object position"
    );
    for j in &report.joints {
        let parent = j.parent.map_or("-".to_string(), |p| p.to_string());
        let _ = writeln!(
            out,
            "{:>3} {:<16} {:>6}  {}  {}  {}  {}",
            j.index,
            j.name,
            parent,
            v3(&j.sample.rotate),
            v3(&j.local.rotate),
            v3(&j.local.translate),
            v3(&j.object.position)
        );
    }
    if !report.servos.is_empty() {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "{:>4}  {:<16} {:<9} {:>10}  {:>10}",
            "id",
            "joint",
            "channel",
            format!("angle {u}"),
            "goal ticks"
        );
        for s in &report.servos {
            let _ = writeln!(
                out,
                "{:>4}  {:<16} {:<9} {:>10.3}  {:>10}",
                s.id,
                s.joint,
                s.channel,
                s.angle,
                s.goal_ticks.map_or("-".to_string(), |t| t.to_string())
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn a_goal_that_cannot_be_computed_is_null_not_zero() {
        let rig = Rig::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../rigs/openmanipulator-x.toml"),
        )
        .unwrap();
        let mut local = vec![SpatialPose::IDENTITY; rig.hierarchy.count()];
        local[1].rotation_deg[1] = f32::NAN; // joint2, servo 12's channel
        local[2].rotation_deg[1] = f32::INFINITY; // joint3, servo 13's
        let servos = servo_reports(&rig, &local);
        let goals: Vec<Option<i32>> = servos.iter().map(|s| s.goal_ticks).collect();
        assert_eq!(goals, [Some(2048), None, None, Some(2048), Some(2048)]);
        let json = serde_json::to_value(&servos).unwrap();
        assert!(json[1]["goal_ticks"].is_null() && json[2]["goal_ticks"].is_null());
        // A pose that lacks a joint altogether: no goal either.
        assert!(servo_reports(&rig, &local[..2])
            .iter()
            .skip(2)
            .all(|s| s.goal_ticks.is_none()));
    }
}
