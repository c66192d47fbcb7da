//! Rig files: one TOML file describes a rig (joints, base pose, channels, Euler order, angle
//! unit, key poses, clips and the servo map) and loads into the fixed-capacity core types.
//!
//! Every mistake is a [`RigError`] naming the file, line and column and what is wrong; the
//! CLI turns it into exit code 2. Nothing in here panics on any input.
//!
//! The core types refer to their hierarchy and keyframe pool by reference. A loaded rig lives
//! for the rest of the process (one rig per run of the CLI), so those two are leaked to get
//! `'static` references instead of making `Rig` self-referential.

use armature_core::clip::{
    ClipIndex, ClipPool, ClipSpec, KeyframeIndex, KeyframePool, TerminusAction,
};
use armature_core::dynamixel::ServoId;
use armature_core::hierarchy::{Hierarchy, NodeIndex, NAME_CAPACITY};
use armature_core::playback::RigRef;
use armature_core::pool::{HierarchicalPosePool, PoseIndex};
use armature_core::pose::{Channels, EulerOrder, SpatialPose};
use armature_core::servo::{
    Direction, Limit, RotationAxis, ServoError, ServoMap, ServoSpec, TickRange,
};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

use armature_core::dynamixel::control_table::{self as ct, Model};

mod targets;

/// Most joints a rig may have.
pub const MAX_JOINTS: usize = 48;
/// Most hierarchical poses (the base pose and key poses).
pub const MAX_POSES: usize = 32;
/// Most keyframes over all clips.
pub const MAX_KEYFRAMES: usize = 256;
/// Most clips.
pub const MAX_CLIPS: usize = 32;
/// Most servos.
pub const MAX_SERVOS: usize = 64;
/// The name by which clips refer to the base pose (pose 0).
pub const BASE_POSE_NAME: &str = "base";

/// The unit of every angle in a rig file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AngleUnit {
    /// Degrees (the default, and what core uses).
    #[default]
    Degrees,
    /// Radians.
    Radians,
}

impl AngleUnit {
    /// The unit's short name: "deg" or "rad".
    pub fn name(self) -> &'static str {
        match self {
            AngleUnit::Degrees => "deg",
            AngleUnit::Radians => "rad",
        }
    }

    /// Converts a value in this unit to degrees.
    pub fn to_degrees(self, v: f64) -> f64 {
        match self {
            AngleUnit::Degrees => v,
            AngleUnit::Radians => v.to_degrees(),
        }
    }

    /// Converts degrees to this unit.
    pub fn from_degrees(self, deg: f64) -> f64 {
        match self {
            AngleUnit::Degrees => deg,
            AngleUnit::Radians => deg.to_radians(),
        }
    }
}

/// Why a rig file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// The file could not be read.
    #[error("{path}: cannot read the rig file: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file is not a valid rig; the position is where the mistake is.
    #[error("{path}:{line}:{column}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (in characters).
        column: usize,
        /// What is wrong.
        message: String,
    },
}

/// One servo of a loaded rig as the host sees it: core's mapping, with its model and its
/// joint's name looked up (a view over [`Rig::servo_map`], not a copy).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigServo<'r> {
    /// The mapping (ID, joint, channel, direction, zero, limits), angles in degrees.
    pub spec: &'r ServoSpec,
    /// The servo's model.
    pub model: &'static Model,
    /// The joint's name.
    pub joint_name: &'r str,
}

impl RigServo<'_> {
    /// The bus ID.
    pub fn id(&self) -> ServoId {
        self.spec.id()
    }
}

/// The core playback view of a host rig, at the host's capacities.
pub type PlaybackRig<'r> = RigRef<'r, MAX_JOINTS, MAX_POSES, MAX_KEYFRAMES, MAX_CLIPS, MAX_SERVOS>;

/// A rig loaded from a file (or a built-in one), ready to animate.
pub struct Rig {
    /// The rig's name.
    pub name: String,
    /// Where it came from (a path, or `built-in:NAME`).
    pub source: PathBuf,
    /// The unit of angles in its file (core works in degrees whatever this says).
    pub angle_unit: AngleUnit,
    /// The hierarchy (leaked: it lives for the rest of the process).
    pub hierarchy: &'static Hierarchy<MAX_JOINTS>,
    /// The pose pool: pose 0 the base pose, then the key poses in file order (boxed: at
    /// full capacity it is about 150 KiB).
    pub pool: Box<HierarchicalPosePool<'static, MAX_JOINTS, MAX_POSES>>,
    /// Pose names by pool index; index 0 is [`BASE_POSE_NAME`].
    pub pose_names: Vec<String>,
    /// The clips over their keyframes.
    pub clips: ClipPool<'static, MAX_KEYFRAMES, MAX_CLIPS>,
    /// The servos in file order.
    pub servo_map: ServoMap<MAX_SERVOS>,
    /// Bus rate, bits per second.
    pub baud: u32,
    /// Largest change of a goal between two frames, ticks (`None`: unlimited).
    pub max_step_ticks: Option<u32>,
}

impl fmt::Debug for Rig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Rig")
            .field("name", &self.name)
            .field("source", &self.source)
            .field("joints", &self.hierarchy.count())
            .field("poses", &self.pose_names)
            .field("clips", &self.clips.count())
            .field("servos", &self.servo_map.len())
            .finish()
    }
}

impl Rig {
    /// Reads and loads a rig file.
    pub fn load(path: &Path) -> Result<Rig, RigError> {
        let text = std::fs::read_to_string(path).map_err(|source| RigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Rig::from_toml(&text, path)
    }

    /// Loads a rig from TOML text; `path` names it in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Rig, RigError> {
        Loader { text, path }.load()
    }

    /// The pool index of the pose called `name` ("base" is pose 0).
    pub fn pose_index(&self, name: &str) -> Option<PoseIndex> {
        self.pose_names
            .iter()
            .position(|n| n == name)
            .map(|i| PoseIndex(i as u16))
    }

    /// The clip called `name`.
    pub fn clip_index(&self, name: &str) -> Option<ClipIndex> {
        self.clips.index_of(name)
    }

    /// The names of all clips, in file order.
    pub fn clip_names(&self) -> Vec<String> {
        self.clips
            .clips()
            .iter()
            .map(|c| c.name().as_str().to_string())
            .collect()
    }

    /// The servos in file order, each with its model and joint name.
    pub fn servos(&self) -> impl ExactSizeIterator<Item = RigServo<'_>> + '_ {
        let specs: Vec<&ServoSpec> = self.servo_map.iter().collect();
        specs.into_iter().map(move |spec| RigServo {
            spec,
            // Every spec of a loaded rig was made from a known model; the fallback only
            // keeps this total.
            model: Model::from_number(spec.model_number()).unwrap_or(&ct::XM430_W350),
            joint_name: self
                .hierarchy
                .node(spec.joint())
                .map_or("?", |n| n.name.as_str()),
        })
    }

    /// The servos' bus IDs, in file order.
    pub fn servo_ids(&self) -> Vec<ServoId> {
        self.servo_map.ids().collect()
    }

    /// What core's player reads of this rig.
    pub fn playback(&self) -> PlaybackRig<'_> {
        RigRef {
            pool: &self.pool,
            clips: &self.clips,
            servos: &self.servo_map,
            max_step_ticks: self.max_step_ticks,
        }
    }

    /// The joint names, in hierarchy order.
    pub fn joint_names(&self) -> Vec<String> {
        self.hierarchy
            .nodes()
            .iter()
            .map(|n| n.name.as_str().to_string())
            .collect()
    }
}

// ----- the file's shape -------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RigFile {
    name: Spanned<String>,
    euler_order: Option<Spanned<String>>,
    angle_unit: Option<Spanned<String>>,
    bus: Option<BusFile>,
    joints: Spanned<Vec<JointFile>>,
    #[serde(default)]
    key_poses: Vec<KeyPoseFile>,
    #[serde(default)]
    clips: Vec<ClipFile>,
    #[serde(default)]
    servos: Vec<ServoFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BusFile {
    baud: Option<Spanned<i64>>,
    max_step_ticks: Option<Spanned<i64>>,
}

type Vec3File = Spanned<[f64; 3]>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    name: Spanned<String>,
    parent: Option<Spanned<String>>,
    rotate: Option<Vec3File>,
    scale: Option<Vec3File>,
    translate: Option<Vec3File>,
    #[serde(default)]
    channels: Vec<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyPoseFile {
    name: Spanned<String>,
    #[serde(default)]
    joints: BTreeMap<Spanned<String>, KeyJointFile>,
    /// A target to solve the pose for (`rig/targets.rs`).
    reach: Option<Spanned<targets::ReachFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyJointFile {
    rotate: Option<Vec3File>,
    scale: Option<Vec3File>,
    translate: Option<Vec3File>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ClipFile {
    name: Spanned<String>,
    keyframes: Spanned<Vec<KeyframeFile>>,
    forward: Option<Spanned<String>>,
    reverse: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyframeFile {
    pose: Spanned<String>,
    duration: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ServoFile {
    id: Spanned<i64>,
    model: Spanned<String>,
    joint: Spanned<String>,
    channel: Spanned<String>,
    direction: Option<Spanned<String>>,
    zero_tick_angle: Spanned<f64>,
    min: Spanned<f64>,
    max: Spanned<f64>,
}

// ----- loading ------------------------------------------------------------------------------

struct Loader<'a> {
    text: &'a str,
    path: &'a Path,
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

/// A number for an error message: as written for ordinary magnitudes, in scientific
/// notation for huge or tiny ones (so 1e300 is not printed as 301 digits).
pub fn number(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn one_of(options: &[&str]) -> String {
    options
        .iter()
        .map(|o| format!("'{o}'"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Loader<'_> {
    fn err(&self, span: Range<usize>, message: impl Into<String>) -> RigError {
        let (line, column) = line_column(self.text, span.start);
        RigError::Invalid {
            path: self.path.to_path_buf(),
            line,
            column,
            message: message.into(),
        }
    }

    fn finite3(&self, v: &Vec3File, what: &str) -> Result<[f64; 3], RigError> {
        let arr = *v.get_ref();
        if let Some(bad) = arr.iter().find(|x| !x.is_finite()) {
            return Err(self.err(v.span(), format!("{what}: {bad} is not a finite number")));
        }
        Ok(arr)
    }

    fn finite(&self, v: &Spanned<f64>, what: &str) -> Result<f64, RigError> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return Err(self.err(v.span(), format!("{what}: {x} is not a finite number")));
        }
        Ok(x)
    }

    /// A finite f64 that also fits in f32 without becoming infinite.
    fn to_f32(&self, v: f64, span: Range<usize>, what: &str) -> Result<f32, RigError> {
        let f = v as f32;
        if !f.is_finite() {
            return Err(self.err(span, format!("{what}: {v} is too large")));
        }
        Ok(f)
    }

    fn vec3_f32(&self, v: [f64; 3], span: Range<usize>, what: &str) -> Result<[f32; 3], RigError> {
        Ok([
            self.to_f32(v[0], span.clone(), what)?,
            self.to_f32(v[1], span.clone(), what)?,
            self.to_f32(v[2], span, what)?,
        ])
    }

    fn load(&self) -> Result<Rig, RigError> {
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
        let (mut pool, pose_names) = self.key_poses(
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
        // Key poses given as targets, solved now that the servo limits are known.
        targets::solve(
            file.key_poses
                .iter()
                .map(|kp| (kp.name.get_ref().as_str(), kp.reach.as_ref())),
            &mut pool,
            &servo_map,
            angle_unit,
            &|span, message| self.err(span, message),
        )?;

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

    fn terminus(
        &self,
        s: Option<&Spanned<String>>,
        clip_names: &[&str],
    ) -> Result<TerminusAction, RigError> {
        let Some(s) = s else {
            return Ok(TerminusAction::Loop);
        };
        let v = s.get_ref().as_str();
        match v {
            "loop" => Ok(TerminusAction::Loop),
            "stop" => Ok(TerminusAction::Stop),
            "ping-pong" | "pingpong" | "ping_pong" => Ok(TerminusAction::PingPong),
            _ => {
                if let Some(target) = v.strip_prefix("play:") {
                    if let Some(i) = clip_names.iter().position(|n| *n == target) {
                        return Ok(TerminusAction::Play(ClipIndex(i as u16)));
                    }
                    return Err(self.err(
                        s.span(),
                        format!("terminus action '{v}' names unknown clip '{target}'"),
                    ));
                }
                Err(self.err(
                    s.span(),
                    format!(
                        "unknown terminus action '{v}' (one of 'loop', 'stop', 'ping-pong', 'play:CLIP')"
                    ),
                ))
            }
        }
    }

    fn clips(
        &self,
        file: &RigFile,
        pose_names: &[String],
    ) -> Result<ClipPool<'static, MAX_KEYFRAMES, MAX_CLIPS>, RigError> {
        if file.clips.len() > MAX_CLIPS {
            return Err(self.err(
                file.clips[MAX_CLIPS].name.span(),
                format!("too many clips: {} (at most {MAX_CLIPS})", file.clips.len()),
            ));
        }
        let clip_names: Vec<&str> = file
            .clips
            .iter()
            .map(|c| c.name.get_ref().as_str())
            .collect();
        let mut keyframes = KeyframePool::<MAX_KEYFRAMES>::new();
        let mut ranges = Vec::new();
        for (ci, clip) in file.clips.iter().enumerate() {
            let cname = clip.name.get_ref().as_str();
            if cname.is_empty() {
                return Err(self.err(clip.name.span(), "clip name is empty"));
            }
            if cname.len() > NAME_CAPACITY {
                return Err(self.err(
                    clip.name.span(),
                    format!("clip name '{cname}' is longer than {NAME_CAPACITY} bytes"),
                ));
            }
            if clip_names[..ci].contains(&cname) {
                return Err(self.err(clip.name.span(), format!("duplicate clip '{cname}'")));
            }
            let kfs = clip.keyframes.get_ref();
            if kfs.is_empty() {
                return Err(self.err(
                    clip.keyframes.span(),
                    format!("clip '{cname}' has no keyframes"),
                ));
            }
            let first = keyframes.count();
            for kf in kfs {
                let pname = kf.pose.get_ref();
                let pose = pose_names.iter().position(|n| n == pname).ok_or_else(|| {
                    self.err(
                        kf.pose.span(),
                        format!("clip '{cname}': unknown key pose '{pname}'"),
                    )
                })?;
                let d = self.finite(&kf.duration, &format!("clip '{cname}': duration"))?;
                if d <= 0.0 {
                    return Err(self.err(
                        kf.duration.span(),
                        format!("clip '{cname}': keyframe duration must be above 0 s, not {d}"),
                    ));
                }
                let d32 = self.to_f32(d, kf.duration.span(), "duration")?;
                keyframes
                    .push(d32, PoseIndex(pose as u16))
                    .map_err(|e| self.err(kf.duration.span(), format!("clip '{cname}': {e}")))?;
            }
            let last = keyframes.count() - 1;
            ranges.push((first, last));
        }
        let keyframes: &'static KeyframePool<MAX_KEYFRAMES> = Box::leak(Box::new(keyframes));
        let mut pool = ClipPool::new(keyframes);
        for (clip, (first, last)) in file.clips.iter().zip(ranges) {
            let fwd = self.terminus(clip.forward.as_ref(), &clip_names)?;
            let rev = self.terminus(clip.reverse.as_ref(), &clip_names)?;
            let spec = ClipSpec::new(
                clip.name.get_ref(),
                KeyframeIndex(first as u16),
                KeyframeIndex(last as u16),
            )
            .with_terminus(fwd, rev);
            pool.push(spec).map_err(|e| {
                self.err(
                    clip.name.span(),
                    format!("clip '{}': {e}", clip.name.get_ref()),
                )
            })?;
        }
        Ok(pool)
    }

    fn servos(
        &self,
        file: &RigFile,
        joint_index: &HashMap<String, NodeIndex>,
        channels: &[Channels],
        unit: AngleUnit,
    ) -> Result<ServoMap<MAX_SERVOS>, RigError> {
        if file.servos.len() > MAX_SERVOS {
            return Err(self.err(
                file.servos[MAX_SERVOS].id.span(),
                format!(
                    "too many servos: {} (at most {MAX_SERVOS})",
                    file.servos.len()
                ),
            ));
        }
        let mut map = ServoMap::new();
        let mut seen: HashMap<u8, usize> = HashMap::new();
        for s in &file.servos {
            let raw = *s.id.get_ref();
            let id = u8::try_from(raw)
                .ok()
                .and_then(ServoId::new)
                .ok_or_else(|| {
                    self.err(
                        s.id.span(),
                        format!("servo ID {raw} is out of range (0..={})", ServoId::MAX),
                    )
                })?;
            if seen.insert(id.get(), map.len()).is_some() {
                return Err(self.err(s.id.span(), format!("duplicate servo ID {raw}")));
            }
            let model = Model::from_name(s.model.get_ref()).ok_or_else(|| {
                self.err(
                    s.model.span(),
                    format!(
                        "servo {raw}: unknown model '{}' (one of {})",
                        s.model.get_ref(),
                        one_of(&ct::MODELS.iter().map(|m| m.name).collect::<Vec<_>>())
                    ),
                )
            })?;
            let jname = s.joint.get_ref();
            let joint = *joint_index.get(jname).ok_or_else(|| {
                self.err(
                    s.joint.span(),
                    format!("servo {raw}: unknown joint '{jname}'"),
                )
            })?;
            let axis = RotationAxis::from_name(s.channel.get_ref()).ok_or_else(|| {
                self.err(
                    s.channel.span(),
                    format!(
                        "servo {raw}: unknown channel '{}' (a servo follows one rotation channel: \
                         'rotate_x', 'rotate_y' or 'rotate_z')",
                        s.channel.get_ref()
                    ),
                )
            })?;
            if !channels[joint.get()].contains(Channels::rotate_axis(axis.index())) {
                return Err(self.err(
                    s.channel.span(),
                    format!(
                        "servo {raw}: joint '{jname}' does not animate {} (its channels: {})",
                        axis.channel_name(),
                        channels[joint.get()]
                    ),
                ));
            }
            let direction = match s
                .direction
                .as_ref()
                .map(|d| (d.get_ref().as_str(), d.span()))
            {
                None | Some(("normal", _)) => Direction::Normal,
                Some(("reversed" | "reverse", _)) => Direction::Reversed,
                Some((other, span)) => {
                    return Err(self.err(
                        span,
                        format!(
                        "servo {raw}: unknown direction '{other}' (one of 'normal', 'reversed')"
                    ),
                    ))
                }
            };
            let zero = self.finite(&s.zero_tick_angle, &format!("servo {raw}: zero_tick_angle"))?;
            let min = self.finite(&s.min, &format!("servo {raw}: min"))?;
            let max = self.finite(&s.max, &format!("servo {raw}: max"))?;
            if min > max {
                return Err(self.err(
                    s.min.span(),
                    format!("servo {raw}: min limit {min} is above max limit {max}"),
                ));
            }
            let zero_deg = self.to_f32(
                unit.to_degrees(zero),
                s.zero_tick_angle.span(),
                "zero_tick_angle",
            )?;
            let min_deg = self.to_f32(unit.to_degrees(min), s.min.span(), "min")?;
            let max_deg = self.to_f32(unit.to_degrees(max), s.max.span(), "max")?;
            let range = TickRange::POSITION_MODE;
            let spec = ServoSpec::new(
                id,
                model.number,
                joint,
                axis,
                direction,
                zero_deg,
                min_deg,
                max_deg,
            )
            .map_err(|e| match e {
                ServoError::LimitOutsideRange { limit, ticks, .. } => {
                    let (span, value) = match limit {
                        Limit::Min => (s.min.span(), min),
                        Limit::Max => (s.max.span(), max),
                    };
                    self.err(
                        span,
                        format!(
                            "servo {raw}: the {} limit {} {} is tick {ticks} (zero_tick_angle \
                             {}), outside the servo's range {range} in position mode ({})",
                            limit.name(),
                            number(value),
                            unit.name(),
                            number(zero),
                            model.name
                        ),
                    )
                }
                other => self.err(s.id.span(), format!("servo {raw}: {other}")),
            })?;
            map.push(spec, channels.len())
                .map_err(|e| self.err(s.id.span(), format!("servo {raw}: {e}")))?;
        }
        Ok(map)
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
