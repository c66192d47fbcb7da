//! Build script: generates the built-in rigs (`rigs::openmanipulator_x`, `rigs::humanoid`)
//! from the rig files in `rigs/`, so that a rig's numbers live in its TOML file and nowhere
//! else. Each file becomes Rust source in `OUT_DIR` that the rig's module `include!`s:
//! `const` tables and `static`s built by core's `const fn` constructors, as a hand-written
//! rig would be, so a rig that core rejects still fails the build.
//!
//! The format is the host's rig-file format (`host/src/rig.rs`), read with the same
//! semantics: numbers are parsed as f64, angles converted to degrees in f64 and then cast
//! `as f32`, so the tables are bit for bit what the host's loader builds (its tests compare
//! the two). Only what a built-in rig needs is read, and anything this script does not
//! understand stops the build with the file and what is wrong rather than being skipped.
//!
//! The rig files live inside the package (`core/rigs/`) so that the published crate can
//! build; the workspace's top-level `rigs/` links to them.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::{env, fs, process};

/// The rig files and the generated modules they become.
const RIGS: [(&str, &str); 2] = [
    ("openmanipulator-x.toml", "openmanipulator_x.rs"),
    ("humanoid.toml", "humanoid.rs"),
];

fn main() {
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets it"));
    for (file, module) in RIGS {
        let path = manifest.join("rigs").join(file);
        println!("cargo:rerun-if-changed={}", path.display());
        // Named as the crate sees it: the same file whichever `rigs/` it is reached through.
        let shown = format!("rigs/{file}");
        let code = fs::read_to_string(&path)
            .map_err(|e| format!("cannot read the rig file: {e}"))
            .and_then(|text| generate(&text, &shown));
        match code {
            Ok(code) => {
                if let Err(e) = fs::write(out.join(module), code) {
                    fail(&path, &format!("cannot write the generated module: {e}"));
                }
            }
            Err(message) => fail(&path, &message),
        }
    }
}

fn fail(path: &Path, message: &str) -> ! {
    eprintln!("error: {}: {message}", path.display());
    process::exit(1);
}

// ----- the file's shape (the host's, restricted to what built-in rigs use) -----------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RigFile {
    name: String,
    euler_order: Option<String>,
    angle_unit: Option<String>,
    bus: Option<Bus>,
    joints: Vec<Joint>,
    #[serde(default)]
    key_poses: Vec<KeyPose>,
    #[serde(default)]
    clips: Vec<Clip>,
    #[serde(default)]
    servos: Vec<Servo>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Bus {
    baud: Option<i64>,
    max_step_ticks: Option<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Joint {
    name: String,
    parent: Option<String>,
    rotate: Option<[f64; 3]>,
    scale: Option<[f64; 3]>,
    translate: Option<[f64; 3]>,
    #[serde(default)]
    channels: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyPose {
    name: String,
    #[serde(default)]
    joints: BTreeMap<String, Delta>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Delta {
    rotate: Option<[f64; 3]>,
    scale: Option<[f64; 3]>,
    translate: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Clip {
    name: String,
    keyframes: Vec<Keyframe>,
    forward: Option<String>,
    reverse: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Keyframe {
    pose: String,
    duration: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Servo {
    id: i64,
    model: String,
    joint: String,
    channel: String,
    direction: Option<String>,
    zero_tick_angle: f64,
    min: f64,
    max: f64,
}

// ----- the rig, checked and in core's terms ------------------------------------------------

/// Rotation (degrees), scale and translation, as the host's loader casts them.
#[derive(Clone, Copy, PartialEq)]
struct Pose([[f32; 3]; 3]);

const IDENTITY: Pose = Pose([[0.0; 3], [1.0; 3], [0.0; 3]]);

struct Channels {
    bits: u16,
    /// The `Channels` expression, from the names the file gives.
    expr: String,
}

struct ServoOut {
    id: u8,
    joint: usize,
    axis: &'static str,
    direction: &'static str,
    zero: f32,
    min: f32,
    max: f32,
}

struct ClipOut {
    name: String,
    first: usize,
    last: usize,
    forward: String,
    reverse: String,
}

struct Rig {
    name: String,
    euler_order: &'static str,
    joints: Vec<(String, Option<usize>)>,
    channels: Vec<Channels>,
    base: Vec<Pose>,
    /// Name, and the (node, delta) entries in node order.
    key_poses: Vec<(String, Vec<(usize, Pose)>)>,
    /// Duration and pose index, clip after clip.
    keyframes: Vec<(f32, usize)>,
    clips: Vec<ClipOut>,
    model: String,
    servos: Vec<ServoOut>,
    baud: u32,
    max_step_ticks: u32,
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

const BASE_POSE_NAME: &str = "base";

/// How messages name core's limit on names; core's constructors do the checking.
const NAME_CAPACITY: &str = "hierarchy::NAME_CAPACITY";

fn generate(text: &str, shown: &str) -> Result<String, String> {
    let file: RigFile = toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())?;
    let rig = check(&file)?;
    Ok(emit(&rig, shown))
}

/// One axis letter set of a channel name, as `Channels::NAMES` spells them.
fn axis_bits(axes: &str) -> Option<u16> {
    Some(match axes {
        "x" => 0b001,
        "y" => 0b010,
        "z" => 0b100,
        "xy" => 0b011,
        "yz" => 0b110,
        "zx" => 0b101,
        "xyz" => 0b111,
        _ => return None,
    })
}

fn channel_bits(name: &str) -> Option<u16> {
    match name {
        "none" => return Some(0),
        "all" => return Some(0x777),
        _ => {}
    }
    let (kind, axes) = name.split_once('_')?;
    let shift = match kind {
        "rotate" => 0,
        "scale" => 4,
        "translate" => 8,
        _ => return None,
    };
    axis_bits(axes).map(|b| b << shift)
}

fn degrees(unit_is_rad: bool, v: f64) -> f64 {
    if unit_is_rad {
        v.to_degrees()
    } else {
        v
    }
}

/// A finite f64 cast to an f32 that is finite too.
fn to_f32(v: f64, what: &str) -> Result<f32, String> {
    if !v.is_finite() {
        return Err(format!("{what}: {v} is not a finite number"));
    }
    let f = v as f32;
    if !f.is_finite() {
        return Err(format!("{what}: {v} is too large"));
    }
    Ok(f)
}

fn vec3(v: [f64; 3], what: &str, convert: impl Fn(f64) -> f64) -> Result<[f32; 3], String> {
    let mut out = [0.0; 3];
    for (o, x) in out.iter_mut().zip(v) {
        if !x.is_finite() {
            return Err(format!("{what}: {x} is not a finite number"));
        }
        *o = to_f32(convert(x), what)?;
    }
    Ok(out)
}

fn pose(
    rotate: Option<[f64; 3]>,
    scale: Option<[f64; 3]>,
    translate: Option<[f64; 3]>,
    rad: bool,
    what: &str,
) -> Result<Pose, String> {
    let mut p = IDENTITY;
    if let Some(r) = rotate {
        p.0[0] = vec3(r, &format!("{what}: rotate"), |x| degrees(rad, x))?;
    }
    if let Some(s) = scale {
        if s.contains(&0.0) {
            return Err(format!("{what}: scale has a zero"));
        }
        p.0[1] = vec3(s, &format!("{what}: scale"), |x| x)?;
    }
    if let Some(t) = translate {
        p.0[2] = vec3(t, &format!("{what}: translate"), |x| x)?;
    }
    Ok(p)
}

/// The components of `p` that `channels` do not animate, if any differ from the identity.
fn outside_channels(p: &Pose, channels: u16) -> bool {
    (0..3).any(|part| {
        (0..3).any(|axis| {
            let animated = channels & (1 << (4 * part + axis)) != 0;
            !animated && p.0[part][axis] != IDENTITY.0[part][axis]
        })
    })
}

/// An UPPER_SNAKE item name for a key pose's table, if its name makes one.
fn table_name(pose: &str) -> Option<String> {
    let ok = pose.starts_with(|c: char| c.is_ascii_lowercase())
        && pose
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    let upper = pose.to_ascii_uppercase();
    (ok && !ITEMS.contains(&upper.as_str())).then_some(upper)
}

fn terminus(action: Option<&str>, clips: &[Clip], what: &str) -> Result<String, String> {
    Ok(match action {
        None | Some("loop") => "crate::clip::TerminusAction::Loop".into(),
        Some("stop") => "crate::clip::TerminusAction::Stop".into(),
        Some("ping-pong" | "pingpong" | "ping_pong") => {
            "crate::clip::TerminusAction::PingPong".into()
        }
        Some(other) => match other.strip_prefix("play:") {
            Some(target) => match clips.iter().position(|c| c.name == target) {
                Some(i) => {
                    format!("crate::clip::TerminusAction::Play(crate::clip::ClipIndex({i}))")
                }
                None => return Err(format!("{what}: '{other}' names unknown clip '{target}'")),
            },
            None => {
                return Err(format!(
                    "{what}: unknown terminus action '{other}' (one of 'loop', 'stop', \
                     'ping-pong', 'play:CLIP')"
                ))
            }
        },
    })
}

/// Names go into comments and docs of the generated module as they are, where a control
/// character (a newline above all) would end the comment early.
fn printable(name: &str, what: &str) -> Result<(), String> {
    if name.chars().any(char::is_control) {
        return Err(format!("{what} {name:?} holds a control character"));
    }
    Ok(())
}

fn check(file: &RigFile) -> Result<Rig, String> {
    printable(&file.name, "the rig name")?;
    let euler_order = match file.euler_order.as_deref().unwrap_or("xyz") {
        "xyz" => "Xyz",
        "yzx" => "Yzx",
        "zxy" => "Zxy",
        "yxz" => "Yxz",
        "xzy" => "Xzy",
        "zyx" => "Zyx",
        other => return Err(format!("unknown Euler order '{other}'")),
    };
    let rad = match file.angle_unit.as_deref() {
        None | Some("deg" | "degrees") => false,
        Some("rad" | "radians") => true,
        Some(other) => {
            return Err(format!(
                "unknown angle unit '{other}' (one of 'deg', 'rad')"
            ))
        }
    };

    // Joints: parents first, as the hierarchy wants them.
    if file.joints.is_empty() {
        return Err("a rig needs at least one joint".into());
    }
    let mut joints: Vec<(String, Option<usize>)> = Vec::new();
    let mut channels = Vec::new();
    let mut base = Vec::new();
    for j in &file.joints {
        let name = &j.name;
        if name.is_empty() {
            return Err("joint name is empty".into());
        }
        printable(name, "joint name")?;
        if joints.iter().any(|(n, _)| n == name) {
            return Err(format!("duplicate joint '{name}'"));
        }
        let parent = match &j.parent {
            None => None,
            Some(p) => match joints.iter().position(|(n, _)| n == p) {
                Some(i) => Some(i),
                None => {
                    return Err(format!(
                        "joint '{name}': parent '{p}' is unknown or not listed before it"
                    ))
                }
            },
        };
        let mut bits = 0;
        let mut names = Vec::new();
        for c in &j.channels {
            let b =
                channel_bits(c).ok_or_else(|| format!("joint '{name}': unknown channel '{c}'"))?;
            bits |= b;
            names.push(format!("crate::pose::Channels::{}", c.to_ascii_uppercase()));
        }
        let expr = match names.split_first() {
            None => "crate::pose::Channels::NONE".to_string(),
            Some((first, rest)) => rest
                .iter()
                .fold(first.clone(), |acc, n| format!("{acc}.union({n})")),
        };
        channels.push(Channels { bits, expr });
        let what = format!("joint '{name}'");
        base.push(pose(j.rotate, j.scale, j.translate, rad, &what)?);
        joints.push((name.clone(), parent));
    }
    let joint_index = |name: &str| joints.iter().position(|(n, _)| n == name);

    // Key poses: deltas from the base pose, in node order within each.
    let mut key_poses: Vec<(String, Vec<(usize, Pose)>)> = Vec::new();
    for kp in &file.key_poses {
        let pname = &kp.name;
        if pname == BASE_POSE_NAME {
            return Err(format!(
                "key pose name '{BASE_POSE_NAME}' is reserved for the base pose"
            ));
        }
        if key_poses.iter().any(|(n, _)| n == pname) {
            return Err(format!("duplicate key pose '{pname}'"));
        }
        if table_name(pname).is_none() {
            return Err(format!(
                "key pose '{pname}': a built-in rig names its table after the key pose, so \
                 the name must be lower_snake_case and not one of the module's items"
            ));
        }
        let mut entries = Vec::new();
        for (jname, d) in &kp.joints {
            let node = joint_index(jname)
                .ok_or_else(|| format!("key pose '{pname}': unknown joint '{jname}'"))?;
            let what = format!("key pose '{pname}', joint '{jname}'");
            let delta = pose(d.rotate, d.scale, d.translate, rad, &what)?;
            if outside_channels(&delta, channels[node].bits) {
                return Err(format!(
                    "{what}: moves a component the joint's channels do not animate"
                ));
            }
            entries.push((node, delta));
        }
        entries.sort_by_key(|(node, _)| *node);
        key_poses.push((pname.clone(), entries));
    }
    let pose_index = |name: &str| {
        if name == BASE_POSE_NAME {
            Some(0)
        } else {
            key_poses.iter().position(|(n, _)| n == name).map(|i| i + 1)
        }
    };

    // Clips over one list of keyframes.
    let mut keyframes = Vec::new();
    let mut clips: Vec<ClipOut> = Vec::new();
    for clip in &file.clips {
        let cname = &clip.name;
        printable(cname, "clip name")?;
        if clips.iter().any(|c| &c.name == cname) {
            return Err(format!("duplicate clip '{cname}'"));
        }
        if clip.keyframes.is_empty() {
            return Err(format!("clip '{cname}' has no keyframes"));
        }
        let first = keyframes.len();
        for kf in &clip.keyframes {
            let pose = pose_index(&kf.pose)
                .ok_or_else(|| format!("clip '{cname}': unknown key pose '{}'", kf.pose))?;
            let d = to_f32(kf.duration, &format!("clip '{cname}': duration"))?;
            if kf.duration <= 0.0 {
                return Err(format!(
                    "clip '{cname}': keyframe duration must be above 0 s, not {}",
                    kf.duration
                ));
            }
            keyframes.push((d, pose));
        }
        clips.push(ClipOut {
            name: cname.clone(),
            first,
            last: keyframes.len() - 1,
            forward: terminus(
                clip.forward.as_deref(),
                &file.clips,
                &format!("clip '{cname}'"),
            )?,
            reverse: terminus(
                clip.reverse.as_deref(),
                &file.clips,
                &format!("clip '{cname}'"),
            )?,
        });
    }

    // Servos: one model for the whole rig, since the module names one model number.
    let mut servos: Vec<ServoOut> = Vec::new();
    let mut model: Option<&str> = None;
    for s in &file.servos {
        let raw = s.id;
        let id = u8::try_from(raw).map_err(|_| format!("servo ID {raw} is out of range"))?;
        if servos.iter().any(|o| o.id == id) {
            return Err(format!("duplicate servo ID {raw}"));
        }
        printable(&s.model, "servo model")?;
        match model {
            None => model = Some(&s.model),
            Some(m) if m == s.model => {}
            Some(m) => {
                return Err(format!(
                    "servo {raw}: model '{}' differs from '{m}': a built-in rig has one \
                     servo model (its SERVO_MODEL_NUMBER)",
                    s.model
                ))
            }
        }
        let joint = joint_index(&s.joint)
            .ok_or_else(|| format!("servo {raw}: unknown joint '{}'", s.joint))?;
        let (axis, index) = match s.channel.as_str() {
            "rotate_x" | "x" => ("X", 0),
            "rotate_y" | "y" => ("Y", 1),
            "rotate_z" | "z" => ("Z", 2),
            other => {
                return Err(format!(
                    "servo {raw}: unknown channel '{other}' (a servo follows one rotation \
                     channel: 'rotate_x', 'rotate_y' or 'rotate_z')"
                ))
            }
        };
        if channels[joint].bits & (1 << index) == 0 {
            return Err(format!(
                "servo {raw}: joint '{}' does not animate {}",
                s.joint, s.channel
            ));
        }
        let direction = match s.direction.as_deref() {
            None | Some("normal") => "Normal",
            Some("reversed" | "reverse") => "Reversed",
            Some(other) => {
                return Err(format!(
                    "servo {raw}: unknown direction '{other}' (one of 'normal', 'reversed')"
                ))
            }
        };
        let angle = |v: f64, field: &str| {
            let what = format!("servo {raw}: {field}");
            if !v.is_finite() {
                return Err(format!("{what}: {v} is not a finite number"));
            }
            to_f32(degrees(rad, v), &what)
        };
        if s.min > s.max {
            return Err(format!(
                "servo {raw}: min limit {} is above max limit {}",
                s.min, s.max
            ));
        }
        servos.push(ServoOut {
            id,
            joint,
            axis,
            direction,
            zero: angle(s.zero_tick_angle, "zero_tick_angle")?,
            min: angle(s.min, "min")?,
            max: angle(s.max, "max")?,
        });
    }
    let model = model
        .ok_or("a built-in rig needs servos (its SERVO_MODEL_NUMBER names their model)")?
        .to_string();

    let bus = file.bus.as_ref();
    let baud = match bus.and_then(|b| b.baud) {
        None => 1_000_000,
        Some(b) => u32::try_from(b).map_err(|_| format!("baud rate {b} is out of range"))?,
    };
    let max_step_ticks = match bus.and_then(|b| b.max_step_ticks) {
        None => {
            return Err(
                "a built-in rig needs [bus] max_step_ticks (its MAX_STEP_TICKS is a number)".into(),
            )
        }
        Some(v @ 1..=4096) => v as u32,
        Some(v) => return Err(format!("max_step_ticks {v} is not in 1..=4096")),
    };

    Ok(Rig {
        name: file.name.clone(),
        euler_order,
        joints,
        channels,
        base,
        key_poses,
        keyframes,
        clips,
        model,
        servos,
        baud,
        max_step_ticks,
    })
}

// ----- the generated module ----------------------------------------------------------------

/// An f32 literal that reads back as exactly `v`: `{:?}` writes the shortest decimal that
/// round-trips, and rustc rounds a literal to the nearest f32 just as `str::parse` does.
fn lit(v: f32) -> String {
    let s = format!("{v:?}");
    assert_eq!(
        s.parse::<f32>().map(f32::to_bits),
        Ok(v.to_bits()),
        "{s} does not round-trip"
    );
    s
}

fn lit3(v: [f32; 3]) -> String {
    format!("[{}, {}, {}]", lit(v[0]), lit(v[1]), lit(v[2]))
}

fn spatial_pose(p: &Pose) -> String {
    format!(
        "crate::pose::SpatialPose::new({}, {}, {})",
        lit3(p.0[0]),
        lit3(p.0[1]),
        lit3(p.0[2])
    )
}

/// A `panic!` of `message`, which may hold any character (it is not a format string).
fn panic(message: &str) -> String {
    format!("panic!(\"{{}}\", {message:?})")
}

/// A `static` built by a `const` constructor returning `Result`: its `Err` fails the build
/// with a message naming the file, and `known` gives one error a message of its own.
fn built(
    shown: &str,
    doc: &str,
    item: &str,
    constructor: &str,
    known: Option<(&str, String)>,
    what: &str,
) -> String {
    let mut o = format!("/// {doc}, built at compile time.\npub static {item} =\n");
    o += &format!("    match {constructor} {{\n        Ok(v) => v,\n");
    if let Some((pattern, message)) = known {
        o += &format!(
            "        Err({pattern}) => {},\n",
            panic(&format!("{shown}: {message}"))
        );
    }
    let message = format!("{shown}: the built-in rig's {what} is invalid");
    o += &format!("        Err(_) => {},\n    }};\n\n", panic(&message));
    o
}

/// "a", "a and b", "a, b and c".
fn list(items: &[&str]) -> String {
    match items {
        [] => "nothing".into(),
        [one] => (*one).into(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

fn emit(rig: &Rig, shown: &str) -> String {
    let mut o = String::new();
    // `write!` to a String cannot fail; the macro below keeps the lines short.
    macro_rules! w {
        ($($arg:tt)*) => {{
            let _ = writeln!(o, $($arg)*);
        }};
    }
    let invalid = |what: &str| {
        let message = format!("{shown}: the built-in rig's {what} is invalid");
        format!("Err(_) => {},", panic(&message))
    };
    let n = rig.joints.len();
    let p = rig.key_poses.len() + 1;

    w!("// Generated by armature-core's build.rs from {shown}: edit that file, not this one.");
    w!("");
    w!("/// Number of joints.");
    w!("pub const NODE_COUNT: usize = {n};");
    w!(
        "/// Number of hierarchical poses: the base pose and {} key pose{}.",
        p - 1,
        if p == 2 { "" } else { "s" }
    );
    w!("pub const POSE_COUNT: usize = {p};");
    w!("/// The Euler order of every rotation.");
    w!(
        "pub const EULER_ORDER: crate::pose::EulerOrder = crate::pose::EulerOrder::{};",
        rig.euler_order
    );
    w!("");

    w!("/// Joint names and parents, in the rig file's order (parents first).");
    w!("pub const JOINTS: [crate::hierarchy::NodeSpec<'static>; NODE_COUNT] = [");
    for (name, parent) in &rig.joints {
        match parent {
            None => w!("    crate::hierarchy::NodeSpec::root({name:?}),"),
            Some(i) => w!("    crate::hierarchy::NodeSpec::child({name:?}, {i}),"),
        }
    }
    w!("];");
    w!("");

    w!("/// The base pose of every joint: rotation (degrees), scale, translation.");
    w!("pub const BASE_POSE: [crate::pose::SpatialPose; NODE_COUNT] = [");
    for ((name, _), pose) in rig.joints.iter().zip(&rig.base) {
        w!("    {}, // {name}", spatial_pose(pose));
    }
    w!("];");
    w!("");

    w!("/// What each joint's key poses animate.");
    w!("pub const CHANNELS: [crate::pose::Channels; NODE_COUNT] = [");
    for ((name, _), c) in rig.joints.iter().zip(&rig.channels) {
        w!("    {}, // {name}", c.expr);
    }
    w!("];");
    w!("");

    for (k, (name, entries)) in rig.key_poses.iter().enumerate() {
        let moved: Vec<&str> = entries
            .iter()
            .map(|(node, _)| rig.joints[*node].0.as_str())
            .collect();
        w!(
            "/// Key pose {}, \"{name}\": moves {} (deltas from the base pose).",
            k + 1,
            list(&moved)
        );
        w!(
            "pub const {}: [crate::pool::KeyPoseEntry; {}] = [",
            table_name(name).expect("checked"),
            entries.len()
        );
        for (node, pose) in entries {
            w!("    crate::pool::KeyPoseEntry {{");
            w!("        node: {node},");
            w!("        pose: {},", spatial_pose(pose));
            w!("    }},");
        }
        w!("];");
        w!("");
    }

    w!("/// The key poses by name, in pool order (pose 1, 2, ...; pose 0 is the base pose).");
    w!("pub const KEY_POSES: [super::NamedKeyPose; POSE_COUNT - 1] = [");
    for (name, _) in &rig.key_poses {
        w!("    super::NamedKeyPose {{");
        w!("        name: {name:?},");
        w!("        entries: &{},", table_name(name).expect("checked"));
        w!("    }},");
    }
    w!("];");
    w!("");

    o.push_str(&built(
        shown,
        "The rig's hierarchy",
        "HIERARCHY: crate::hierarchy::Hierarchy<NODE_COUNT>",
        "crate::hierarchy::Hierarchy::from_specs(&JOINTS)",
        Some((
            "crate::hierarchy::HierarchyError::NameTooLong { .. }",
            format!("a joint name is longer than {NAME_CAPACITY} bytes"),
        )),
        "hierarchy",
    ));

    o.push_str(&built(
        shown,
        "The rig's pose pool (the base pose and the key poses)",
        "POOL: crate::pool::HierarchicalPosePool<'static, NODE_COUNT, POSE_COUNT>",
        "crate::pool::HierarchicalPosePool::from_tables(&HIERARCHY, EULER_ORDER, &CHANNELS, \
         &BASE_POSE, &super::key_entries(&KEY_POSES))",
        None,
        "pose pool",
    ));

    w!("/// Model number of the {}, the rig's servo.", rig.model);
    w!("pub const SERVO_MODEL_NUMBER: crate::dynamixel::control_table::ModelNumber =");
    w!("    match super::model_number({:?}) {{", rig.model);
    w!("        Some(m) => m,");
    let message = format!(
        "{shown}: servo model '{}' is not one of core's control tables",
        rig.model
    );
    w!("        None => {},", panic(&message));
    w!("    }};");
    w!("");

    w!("/// Bus rate of the rig, bits per second.");
    w!("pub const BAUD_RATE: u32 = {};", rig.baud);
    let message = format!(
        "{shown}: baud rate {} is not one Dynamixel X-series servos use",
        rig.baud
    );
    w!("const _: () = if crate::dynamixel::control_table::baud_code(BAUD_RATE).is_none() {{");
    w!("    {};", panic(&message));
    w!("}};");
    w!("");

    w!("/// Number of servos.");
    w!("pub const SERVO_COUNT: usize = {};", rig.servos.len());
    w!("");
    w!("/// The servo map, in the rig file's order: each servo's ID, joint and rotation channel,");
    w!("/// direction, the joint angle at tick 0, and the joint's limits (degrees).");
    w!("pub const SERVOS: [crate::servo::ServoSpec; SERVO_COUNT] = [");
    for s in &rig.servos {
        let id = s.id;
        w!("    match crate::servo::ServoSpec::new(");
        w!("        match crate::dynamixel::ServoId::new({id}) {{");
        w!("            Some(i) => i,");
        let message = format!("{shown}: servo ID {id} is out of range");
        w!("            None => {},", panic(&message));
        w!("        }},");
        w!("        SERVO_MODEL_NUMBER,");
        w!(
            "        crate::hierarchy::NodeIndex({}), // {}",
            s.joint,
            rig.joints[s.joint].0
        );
        w!("        crate::servo::RotationAxis::{},", s.axis);
        w!("        crate::servo::Direction::{},", s.direction);
        w!("        {},", lit(s.zero));
        w!("        {},", lit(s.min));
        w!("        {},", lit(s.max));
        w!("    ) {{");
        w!("        Ok(s) => s,");
        let message = format!(
            "{shown}: servo {id}: a limit is outside the servo's ticks in position mode \
             (min and max count from zero_tick_angle)"
        );
        w!(
            "        Err(crate::servo::ServoError::LimitOutsideRange {{ .. }}) => {},",
            panic(&message)
        );
        w!("        {}", invalid(&format!("servo {id}")));
        w!("    }},");
    }
    w!("];");
    w!("");

    o.push_str(&built(
        shown,
        "The servo map",
        "SERVO_MAP: crate::servo::ServoMap<SERVO_COUNT>",
        "crate::servo::ServoMap::from_specs(&SERVOS, NODE_COUNT)",
        None,
        "servo map",
    ));

    w!("/// The most a goal moves per frame, ticks: `[bus] max_step_ticks` of {shown}.");
    w!("pub const MAX_STEP_TICKS: u32 = {};", rig.max_step_ticks);
    w!("");

    w!("/// Number of keyframes over all clips.");
    w!("pub const KEYFRAME_COUNT: usize = {};", rig.keyframes.len());
    w!("/// Number of clips.");
    w!("pub const CLIP_COUNT: usize = {};", rig.clips.len());
    w!("");

    let pose_name = |i: usize| {
        if i == 0 {
            BASE_POSE_NAME
        } else {
            rig.key_poses[i - 1].0.as_str()
        }
    };
    w!("/// Keyframes of all clips, clip after clip: (duration in seconds, pose).");
    w!("pub const KEYFRAMES: [crate::clip::KeyframeSpec; KEYFRAME_COUNT] = [");
    for clip in &rig.clips {
        w!("    // {}", clip.name);
        for &(d, pose) in &rig.keyframes[clip.first..=clip.last] {
            w!(
                "    crate::clip::KeyframeSpec::new({}, crate::pool::PoseIndex({pose})), // {}",
                lit(d),
                pose_name(pose)
            );
        }
    }
    w!("];");
    w!("");

    o.push_str(&built(
        shown,
        "The rig's keyframes",
        "KEYFRAME_POOL: crate::clip::KeyframePool<KEYFRAME_COUNT>",
        "crate::clip::KeyframePool::from_specs(&KEYFRAMES)",
        None,
        "keyframe list",
    ));

    let names: Vec<String> = rig
        .clips
        .iter()
        .map(|c| format!("\"{}\"", c.name))
        .collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    w!(
        "/// The clips ({}), each over a range of [`KEYFRAMES`] with its terminus actions.",
        list(&names)
    );
    w!("pub const CLIPS: [crate::clip::ClipSpec<'static>; CLIP_COUNT] = [");
    for c in &rig.clips {
        w!(
            "    crate::clip::ClipSpec::new({:?}, crate::clip::KeyframeIndex({}), crate::clip::KeyframeIndex({}))",
            c.name,
            c.first,
            c.last
        );
        w!("        .with_terminus({}, {}),", c.forward, c.reverse);
    }
    w!("];");
    w!("");

    o.push_str(&built(
        shown,
        "The rig's clips",
        "CLIP_POOL: crate::clip::ClipPool<'static, KEYFRAME_COUNT, CLIP_COUNT>",
        "crate::clip::ClipPool::from_specs(&KEYFRAME_POOL, &CLIPS)",
        Some((
            "crate::clip::ClipError::ClipName { .. }",
            format!("a clip name is empty or longer than {NAME_CAPACITY} bytes"),
        )),
        "clip list",
    ));

    w!(
        "/// Everything playback reads of the rig (`name = {:?}`).",
        rig.name
    );
    w!("pub static RIG: crate::playback::RigRef<");
    w!("    'static,");
    w!("    NODE_COUNT,");
    w!("    POSE_COUNT,");
    w!("    KEYFRAME_COUNT,");
    w!("    CLIP_COUNT,");
    w!("    SERVO_COUNT,");
    w!("> = crate::playback::RigRef {{");
    w!("    pool: &POOL,");
    w!("    clips: &CLIP_POOL,");
    w!("    servos: &SERVO_MAP,");
    w!("    max_step_ticks: Some(MAX_STEP_TICKS),");
    w!("}};");
    o
}
