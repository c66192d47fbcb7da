//! The loader: parses the TOML text, turns byte spans into file:line:column, and checks
//! the file section by section (the header, joints and key poses here; clips in `clips.rs`,
//! servos in `servos.rs`) while it builds the core types.

use super::convert::AngleUnit;
use super::schema::{JointFile, RigFile};
use super::{Rig, RigError, BASE_POSE_NAME, MAX_JOINTS, MAX_POSES};
use armature_core::dynamixel::control_table as ct;
use armature_core::hierarchy::{Hierarchy, NodeIndex, NAME_CAPACITY};
use armature_core::pool::{HierarchicalPosePool, PoseIndex};
use armature_core::pose::{Channels, EulerOrder, SpatialPose};
use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;

/// Loads one rig file's text; every error names `path` and a place in `text`.
pub(super) struct Loader<'a> {
    pub(super) text: &'a str,
    pub(super) path: &'a Path,
}

/// 1-based line and column (in characters) of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}

/// The choices a message offers, quoted: `'a', 'b', 'c'`.
pub(super) fn one_of(options: &[&str]) -> String {
    options
        .iter()
        .map(|o| format!("'{o}'"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Loader<'_> {
    pub(super) fn err(&self, span: Range<usize>, message: impl Into<String>) -> RigError {
        let (line, column) = line_column(self.text, span.start);
        RigError::Invalid {
            path: self.path.to_path_buf(),
            line,
            column,
            message: message.into(),
        }
    }

    pub(super) fn load(&self) -> Result<Rig, RigError> {
        let file: RigFile = toml::from_str(self.text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            self.err(span, e.message().trim_end().to_string())
        })?;

        let euler_order = match &file.euler_order {
            None => EulerOrder::Xyz,
            Some(s) => EulerOrder::from_name(s.get_ref()).ok_or_else(|| {
                let names: Vec<&str> = EulerOrder::ALL.iter().map(|o| o.name()).collect();
                self.err(
                    s.span(),
                    format!(
                        "unknown Euler order '{}' (one of {})",
                        s.get_ref(),
                        one_of(&names)
                    ),
                )
            })?,
        };
        let angle_unit = match file
            .angle_unit
            .as_ref()
            .map(|s| (s.get_ref().as_str(), s.span()))
        {
            None => AngleUnit::Degrees,
            Some(("deg" | "degrees", _)) => AngleUnit::Degrees,
            Some(("rad" | "radians", _)) => AngleUnit::Radians,
            Some((other, span)) => {
                return Err(self.err(
                    span,
                    format!("unknown angle unit '{other}' (one of 'deg', 'rad')"),
                ))
            }
        };

        let (hierarchy, joint_index, channels, base) = self.joints(&file, angle_unit)?;
        let (pool, pose_names) = self.key_poses(
            &file,
            hierarchy,
            &joint_index,
            &channels,
            &base,
            euler_order,
            angle_unit,
        )?;
        let clips = self.clips(&file, &pose_names)?;
        let servo_map = self.servos(&file, &joint_index, &channels, angle_unit)?;

        let baud = match file.bus.as_ref().and_then(|b| b.baud.as_ref()) {
            None => 1_000_000,
            Some(b) => {
                let v = *b.get_ref();
                match u32::try_from(v)
                    .ok()
                    .filter(|r| ct::baud_code(*r).is_some())
                {
                    Some(rate) => rate,
                    None => {
                        let rates: Vec<String> = (0..=7u8)
                            .filter_map(ct::baud_rate)
                            .map(|r| r.to_string())
                            .collect();
                        return Err(self.err(
                            b.span(),
                            format!(
                                "baud rate {v} is not one Dynamixel X-series servos use ({})",
                                rates.join(", ")
                            ),
                        ));
                    }
                }
            }
        };
        let max_step_ticks = match file.bus.as_ref().and_then(|b| b.max_step_ticks.as_ref()) {
            None => None,
            Some(s) => {
                let v = *s.get_ref();
                if !(1..=4096).contains(&v) {
                    return Err(
                        self.err(s.span(), format!("max_step_ticks {v} is not in 1..=4096"))
                    );
                }
                Some(v as u32)
            }
        };

        Ok(Rig {
            name: file.name.into_inner(),
            source: self.path.to_path_buf(),
            angle_unit,
            hierarchy,
            pool,
            pose_names,
            clips,
            servo_map,
            baud,
            max_step_ticks,
        })
    }

    #[allow(clippy::type_complexity)]
    fn joints(
        &self,
        file: &RigFile,
        unit: AngleUnit,
    ) -> Result<
        (
            &'static Hierarchy<MAX_JOINTS>,
            HashMap<String, NodeIndex>,
            Vec<Channels>,
            Vec<SpatialPose>,
        ),
        RigError,
    > {
        let joints = file.joints.get_ref();
        if joints.is_empty() {
            return Err(self.err(file.joints.span(), "a rig needs at least one joint"));
        }
        // All names first, so "parent defined after its child" can be told from "unknown".
        let mut first_seen: HashMap<&str, usize> = HashMap::new();
        for (i, j) in joints.iter().enumerate() {
            let name = j.name.get_ref().as_str();
            if name.is_empty() {
                return Err(self.err(j.name.span(), "joint name is empty"));
            }
            if name.len() > NAME_CAPACITY {
                return Err(self.err(
                    j.name.span(),
                    format!(
                        "joint name '{name}' is {} bytes long; at most {NAME_CAPACITY} allowed",
                        name.len()
                    ),
                ));
            }
            if let Some(&prev) = first_seen.get(name) {
                return Err(self.err(
                    j.name.span(),
                    format!(
                        "duplicate joint '{name}' (joint {} has the same name)",
                        prev + 1
                    ),
                ));
            }
            first_seen.insert(name, i);
        }
        if joints.len() > MAX_JOINTS {
            return Err(self.err(
                joints[MAX_JOINTS].name.span(),
                format!("too many joints: {} (at most {MAX_JOINTS})", joints.len()),
            ));
        }

        let mut hierarchy = Hierarchy::<MAX_JOINTS>::new();
        let mut index = HashMap::new();
        let mut channels = Vec::with_capacity(joints.len());
        let mut base = Vec::with_capacity(joints.len());
        for (i, j) in joints.iter().enumerate() {
            let name = j.name.get_ref().as_str();
            let parent = match &j.parent {
                None => None,
                Some(p) => {
                    let pname = p.get_ref().as_str();
                    match first_seen.get(pname) {
                        None => {
                            return Err(self.err(
                                p.span(),
                                format!("joint '{name}': unknown parent joint '{pname}'"),
                            ))
                        }
                        Some(&pi) if pi == i => {
                            return Err(self.err(
                                p.span(),
                                format!("joint '{name}' is its own parent (a cycle)"),
                            ))
                        }
                        Some(&pi) if pi > i => {
                            let cycle = self.leads_back(joints, &first_seen, pi, i);
                            let msg = if cycle {
                                format!(
                                    "joint '{name}': parent '{pname}' descends from '{name}' (a cycle)"
                                )
                            } else {
                                format!(
                                    "joint '{name}': parent '{pname}' is defined after it \
                                     (list parents before their children)"
                                )
                            };
                            return Err(self.err(p.span(), msg));
                        }
                        Some(&pi) => Some(pi as u16),
                    }
                }
            };
            let node = hierarchy
                .push(name, parent)
                .map_err(|e| self.err(j.name.span(), format!("joint '{name}': {e}")))?;
            index.insert(name.to_string(), node);

            let mut ch = Channels::NONE;
            for c in &j.channels {
                let flags = Channels::from_name(c.get_ref()).ok_or_else(|| {
                    let mut names: Vec<&str> = Channels::NAMES.iter().map(|(n, _)| *n).collect();
                    names.push("none");
                    names.push("all");
                    self.err(
                        c.span(),
                        format!(
                            "joint '{name}': unknown channel '{}' (one of {})",
                            c.get_ref(),
                            one_of(&names)
                        ),
                    )
                })?;
                ch = ch.union(flags);
            }
            channels.push(ch);

            let rot = match &j.rotate {
                Some(v) => {
                    let r = self.finite3(v, &format!("joint '{name}': rotate"))?;
                    let deg = r.map(|x| unit.to_degrees(x));
                    self.vec3_f32(deg, v.span(), &format!("joint '{name}': rotate"))?
                }
                None => [0.0; 3],
            };
            let scale = match &j.scale {
                Some(v) => {
                    let s = self.finite3(v, &format!("joint '{name}': scale"))?;
                    if s.contains(&0.0) {
                        return Err(self.err(v.span(), format!("joint '{name}': scale has a zero")));
                    }
                    self.vec3_f32(s, v.span(), &format!("joint '{name}': scale"))?
                }
                None => [1.0; 3],
            };
            let translate = match &j.translate {
                Some(v) => {
                    let t = self.finite3(v, &format!("joint '{name}': translate"))?;
                    self.vec3_f32(t, v.span(), &format!("joint '{name}': translate"))?
                }
                None => [0.0; 3],
            };
            base.push(SpatialPose::new(rot, scale, translate));
        }
        Ok((Box::leak(Box::new(hierarchy)), index, channels, base))
    }

    /// True when following parents from joint `from` reaches joint `target` (a cycle).
    fn leads_back(
        &self,
        joints: &[JointFile],
        names: &HashMap<&str, usize>,
        from: usize,
        target: usize,
    ) -> bool {
        let mut cur = from;
        for _ in 0..joints.len() {
            let Some(p) = joints[cur].parent.as_ref() else {
                return false;
            };
            let Some(&pi) = names.get(p.get_ref().as_str()) else {
                return false;
            };
            if pi == target {
                return true;
            }
            cur = pi;
        }
        false
    }

    #[allow(clippy::too_many_arguments)]
    fn key_poses(
        &self,
        file: &RigFile,
        hierarchy: &'static Hierarchy<MAX_JOINTS>,
        joint_index: &HashMap<String, NodeIndex>,
        channels: &[Channels],
        base: &[SpatialPose],
        order: EulerOrder,
        unit: AngleUnit,
    ) -> Result<
        (
            Box<HierarchicalPosePool<'static, MAX_JOINTS, MAX_POSES>>,
            Vec<String>,
        ),
        RigError,
    > {
        let count = file.key_poses.len() + 1;
        if count > MAX_POSES {
            return Err(self.err(
                file.key_poses[MAX_POSES - 1].name.span(),
                format!(
                    "too many key poses: {} (at most {})",
                    count - 1,
                    MAX_POSES - 1
                ),
            ));
        }
        let mut pool = Box::new(
            HierarchicalPosePool::new(hierarchy, count, order)
                .map_err(|e| self.err(0..0, e.to_string()))?,
        );
        for (n, (b, c)) in base.iter().zip(channels).enumerate() {
            let node = NodeIndex(n as u16);
            let span = file.joints.get_ref()[n].name.span();
            pool.set_channels(node, *c)
                .map_err(|e| self.err(span.clone(), e.to_string()))?;
            pool.set_spatial_pose(PoseIndex::BASE, node, *b)
                .map_err(|e| self.err(span, e.to_string()))?;
        }
        let mut names = vec![BASE_POSE_NAME.to_string()];
        for (k, kp) in file.key_poses.iter().enumerate() {
            let pname = kp.name.get_ref();
            if pname.is_empty() {
                return Err(self.err(kp.name.span(), "key pose name is empty"));
            }
            if names.iter().any(|n| n == pname) {
                let what = if pname == BASE_POSE_NAME {
                    format!("key pose name '{BASE_POSE_NAME}' is reserved for the base pose")
                } else {
                    format!("duplicate key pose '{pname}'")
                };
                return Err(self.err(kp.name.span(), what));
            }
            names.push(pname.clone());
            let pose = PoseIndex(k as u16 + 1);
            for (jname, kj) in &kp.joints {
                let node = *joint_index.get(jname.get_ref()).ok_or_else(|| {
                    self.err(
                        jname.span(),
                        format!("key pose '{pname}': unknown joint '{}'", jname.get_ref()),
                    )
                })?;
                let what = |field: &str| {
                    format!("key pose '{pname}', joint '{}': {field}", jname.get_ref())
                };
                let rot = match &kj.rotate {
                    Some(v) => {
                        let r = self.finite3(v, &what("rotate"))?;
                        self.vec3_f32(r.map(|x| unit.to_degrees(x)), v.span(), &what("rotate"))?
                    }
                    None => [0.0; 3],
                };
                let scale = match &kj.scale {
                    Some(v) => {
                        let s = self.finite3(v, &what("scale"))?;
                        if s.contains(&0.0) {
                            return Err(self.err(v.span(), format!("{} has a zero", what("scale"))));
                        }
                        self.vec3_f32(s, v.span(), &what("scale"))?
                    }
                    None => [1.0; 3],
                };
                let translate = match &kj.translate {
                    Some(v) => {
                        let t = self.finite3(v, &what("translate"))?;
                        self.vec3_f32(t, v.span(), &what("translate"))?
                    }
                    None => [0.0; 3],
                };
                let delta = SpatialPose::new(rot, scale, translate);
                let ch = channels[node.get()];
                if delta.masked(ch) != delta {
                    return Err(self.err(
                        jname.span(),
                        format!(
                            "key pose '{pname}' moves joint '{}' on a component its channels \
                             ({ch}) do not animate; add the channel to the joint or remove the value",
                            jname.get_ref()
                        ),
                    ));
                }
                pool.set_spatial_pose(pose, node, delta)
                    .map_err(|e| self.err(jname.span(), e.to_string()))?;
            }
        }
        Ok((pool, names))
    }
}

#[cfg(test)]
mod tests {
    use super::line_column;

    #[test]
    fn positions_are_one_based() {
        let t = "ab\ncdé\nf";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, 3), (2, 1));
        assert_eq!(line_column(t, 8), (3, 1));
        assert_eq!(line_column(t, 7), (2, 4));
        assert_eq!(line_column(t, 999), (3, 2));
    }
}
