//! From the rig file as read to a [`Rig`] in core's terms, with the host loader's
//! semantics: angles in degrees as f64, then cast `as f32`. Whatever a built-in rig cannot
//! be (an unknown name, a value out of range, a key pose that moves what its joint does not
//! animate) is an error naming the place in the file; what only core's constructors can
//! judge is left to them, in the generated module, where it still fails the build.

use crate::rig::{table_name, Channels, ClipOut, Pose, Rig, ServoOut, BASE_POSE_NAME, IDENTITY};
use crate::schema::{Clip, RigFile};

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

pub(crate) fn check(file: &RigFile) -> Result<Rig, String> {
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
        base.push(pose(
            j.rotate.map(|t| t.0),
            j.scale.map(|t| t.0),
            j.translate.map(|t| t.0),
            rad,
            &what,
        )?);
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
            let delta = pose(
                d.rotate.map(|t| t.0),
                d.scale.map(|t| t.0),
                d.translate.map(|t| t.0),
                rad,
                &what,
            )?;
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
