//! The command line: every command's arguments (clap), and the checks that turn a value
//! clap accepted into one the tool can use, or into a message that says what is wrong and
//! what would do. Nothing here touches a servo; every check runs before the bus is opened.

use crate::stream::OnExit;
use crate::view::ViewDir;
use armature_core::dynamixel::control_table as ct;
use armature_core::dynamixel::ServoId;
use armature_core::state::InterpolationMode;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};

/// Slowest frame rate `play` takes.
pub const MIN_RATE_HZ: f64 = 0.1;
/// Fastest frame rate `play` takes.
pub const MAX_RATE_HZ: f64 = 10_000.0;
/// Fastest frame rate of the viewer.
pub const MAX_VIEW_RATE_HZ: f64 = 240.0;
/// Longest `play --duration`: a day.
pub const MAX_DURATION_S: f64 = 86_400.0;
/// Most passes `play --loops` takes.
pub const MAX_LOOPS: u32 = 1_000_000;
/// Largest clip time `pose` and `render` take, seconds (f32 keeps milliseconds up there).
pub const MAX_TIME_S: f64 = 1_000_000.0;

/// A value on the command line that cannot be used; exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ArgError(pub String);

fn bad(msg: impl Into<String>) -> ArgError {
    ArgError(msg.into())
}

/// A number for a message: as written for ordinary magnitudes, in scientific notation for
/// huge or tiny ones.
pub fn number(v: f64) -> String {
    crate::rig::number(v)
}

/// `--rate`: finite, within `min..=max`.
pub fn check_rate(rate: f64, min: f64, max: f64) -> Result<f64, ArgError> {
    if rate.is_finite() && (min..=max).contains(&rate) {
        Ok(rate)
    } else {
        Err(bad(format!(
            "--rate {} Hz is out of range: give {} to {} frames per second",
            number(rate),
            number(min),
            number(max)
        )))
    }
}

/// `--duration`: finite, above 0, at most [`MAX_DURATION_S`].
pub fn check_duration(d: f64) -> Result<f64, ArgError> {
    if d.is_finite() && d > 0.0 && d <= MAX_DURATION_S {
        Ok(d)
    } else {
        Err(bad(format!(
            "--duration {} s is out of range: give more than 0 and at most {} seconds",
            number(d),
            number(MAX_DURATION_S)
        )))
    }
}

/// `--time` of `pose` and `render`: finite, within ±[`MAX_TIME_S`].
pub fn check_time(t: f64) -> Result<f32, ArgError> {
    if t.is_finite() && t.abs() <= MAX_TIME_S {
        Ok(t as f32)
    } else {
        Err(bad(format!(
            "--time {} s is out of range: give a number of seconds within ±{}",
            number(t),
            number(MAX_TIME_S)
        )))
    }
}

/// A whole-number option as clap parses it: any sign and any number of digits reach the
/// range check, so "-1" and "99999999999999999999" are answered with the option's range,
/// not with clap's "unexpected argument" or the limits of `u32`.
fn whole_in(text: &str, range: std::ops::RangeInclusive<u32>, unit: &str) -> Result<u32, String> {
    let n = armature_sim::cli::whole_number(text).ok_or_else(|| {
        format!(
            "not a whole number; give {} to {} {unit}",
            range.start(),
            range.end()
        )
    })?;
    u32::try_from(n)
        .ok()
        .filter(|n| range.contains(n))
        .ok_or_else(|| {
            format!(
                "out of range; give {} to {} {unit}",
                range.start(),
                range.end()
            )
        })
}

/// `--loops`: 1 to [`MAX_LOOPS`].
pub fn loops_arg(text: &str) -> Result<u32, String> {
    whole_in(text, 1..=MAX_LOOPS, "passes")
}

/// `--read-every`: any count of frames, 0 for never.
pub fn read_every_arg(text: &str) -> Result<u32, String> {
    whole_in(text, 0..=u32::MAX, "frames (0: never)")
}

/// `--max-missed-reads`: at least 1.
pub fn missed_reads_arg(text: &str) -> Result<u32, String> {
    whole_in(text, 1..=u32::MAX, "reads")
}

/// `--baud`: one of the rates X-series servos use.
pub fn baud_arg(text: &str) -> Result<u32, String> {
    let rates: Vec<String> = (0..=7u8)
        .filter_map(ct::baud_rate)
        .map(|r| r.to_string())
        .collect();
    armature_sim::cli::whole_number(text)
        .and_then(|n| u32::try_from(n).ok())
        .filter(|&b| ct::baud_code(b).is_some())
        .ok_or_else(|| {
            format!(
                "not a rate Dynamixel X-series servos use; give one of {}",
                rates.join(", ")
            )
        })
}

fn one_id(text: &str, whole: &str) -> Result<u8, ArgError> {
    if text.trim().is_empty() {
        return Err(bad(format!(
            "--ids {whole}: an empty item (two commas, or a dash with no number)"
        )));
    }
    if armature_sim::cli::whole_number(text).is_none() {
        return Err(bad(format!(
            "--ids {whole}: '{}' is not an ID (give numbers, ranges A-B, separated by commas)",
            text.trim()
        )));
    }
    armature_sim::cli::parse_id(text)
        .map(ServoId::get)
        .map_err(|e| bad(format!("--ids {whole}: {e}")))
}

/// `--ids`: a list of IDs and ranges ("1,2,5", "0-252", "1-3,7"), each ID one servo's
/// (0..=252), none twice, in the order given.
pub fn parse_ids(s: &str) -> Result<Vec<ServoId>, ArgError> {
    let mut out: Vec<ServoId> = Vec::new();
    if s.trim().is_empty() {
        return Err(bad("--ids: no IDs given"));
    }
    for part in s.split(',') {
        let (lo, hi) = match part.split_once('-') {
            Some((a, b)) => (one_id(a, s)?, one_id(b, s)?),
            None => {
                let v = one_id(part, s)?;
                (v, v)
            }
        };
        if lo > hi {
            return Err(bad(format!(
                "--ids {s}: the range {} runs backwards",
                part.trim()
            )));
        }
        for id in lo..=hi {
            let Some(id) = ServoId::new(id) else {
                continue; // unreachable: every number here is at most 252
            };
            if out.contains(&id) {
                return Err(bad(format!("--ids {s}: ID {id} is given twice")));
            }
            out.push(id);
        }
    }
    Ok(out)
}

/// Largest target coordinate `reach --to` takes, metres: far beyond any servo rig.
pub const MAX_TARGET_M: f64 = 1000.0;

/// `reach --to`: three finite numbers `X,Y,Z`, each within ±[`MAX_TARGET_M`].
pub fn parse_point(text: &str) -> Result<[f64; 3], ArgError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(bad(format!(
            "--to {text}: give three numbers X,Y,Z (metres, object space), e.g. 0.2,0,0.1"
        )));
    };
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip([x, y, z]) {
        let v: f64 = p
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| bad(format!("--to {text}: '{p}' is not a finite number")))?;
        if v.abs() > MAX_TARGET_M {
            return Err(bad(format!(
                "--to {text}: {} m is out of range: give coordinates within ±{} m",
                number(v),
                number(MAX_TARGET_M)
            )));
        }
        *o = v;
    }
    Ok(out)
}

/// `reach --pitch`: finite, within ±90 degrees.
pub fn check_pitch(p: f64) -> Result<f64, ArgError> {
    if p.is_finite() && p.abs() <= 90.0 {
        Ok(p)
    } else {
        Err(bad(format!(
            "--pitch {} deg is out of range: give -90 (pointing up) to 90 (pointing down)",
            number(p)
        )))
    }
}

/// `reach --tolerance`: finite, from a micrometre to a metre.
pub fn check_tolerance(t: f64) -> Result<f64, ArgError> {
    if t.is_finite() && (1e-6..=1.0).contains(&t) {
        Ok(t)
    } else {
        Err(bad(format!(
            "--tolerance {} m is out of range: give 0.000001 to 1 metre",
            number(t)
        )))
    }
}

/// What `render` writes, by the output's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PictureFormat {
    /// `.svg`.
    Svg,
    /// `.png`.
    Png,
}

/// `render --out`: a name ending in `.svg` or `.png` (any case).
pub fn picture_format(path: &Path) -> Result<PictureFormat, ArgError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("svg") => Ok(PictureFormat::Svg),
        Some(e) if e.eq_ignore_ascii_case("png") => Ok(PictureFormat::Png),
        Some(e) => Err(bad(format!(
            "--out {}: armature writes .svg or .png pictures, not .{e}",
            path.display()
        ))),
        None => Err(bad(format!(
            "--out {}: name the picture FILE.svg or FILE.png",
            path.display()
        ))),
    }
}

/// The whole command line.
#[derive(Parser)]
#[command(
    name = "armature",
    version,
    about = "Hierarchical pose-to-pose animation for Dynamixel servo rigs",
    long_about = "Loads a rig (joints, key poses, clips and a servo map, in TOML), runs the \
                  four-phase update (interpolate, concatenate, convert, forward kinematics) \
                  and streams the joint angles to ROBOTIS Dynamixel servos over Protocol 2.0. \
                  Without --port, `play` streams to a built-in virtual servo bus.\n\n\
                  Exit codes: 0 success; 1 a failure while running (bus fault, missing servo, \
                  a write that failed); 2 bad input (arguments, rig file); 130, 143, 129 ended \
                  by SIGINT (Ctrl-C), SIGTERM, SIGHUP, after the exit policy ran.",
    after_help = "Examples:\n  armature play rigs/openmanipulator-x.toml\n  armature pose rigs/openmanipulator-x.toml --key reach_forward\n  armature ports\n  armature scan --port /dev/ttyUSB0"
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Every command.
#[derive(Subcommand)]
pub enum Command {
    /// Stream a clip to the servos of a rig.
    #[command(
        after_help = "Examples:\n  armature play rigs/openmanipulator-x.toml                 # virtual servos\n  armature play rigs/openmanipulator-x.toml --clip wave --loops 3 --port /dev/ttyUSB0\n  armature play rigs/humanoid.toml --interp step --duration 5 --read-every 0 --log run.csv\n\nBefore streaming, every servo of the rig is pinged, its model and operating mode \
checked and its present position read; Goal Position is set to it, then torque is enabled, \
so nothing moves then. A servo outside its joint limits is eased in at max_step_ticks per \
frame (or refused with --refuse-outside-limits). Goals are clamped to each joint's limits \
and move at most the rig's max_step_ticks per frame; a late frame is dropped, never sent in \
a burst. On a fault, a signal or a closed output, streaming stops and --on-exit applies."
    )]
    Play(PlayArgs),
    /// Compute one pose and print every joint and servo.
    #[command(
        after_help = "Examples:\n  armature pose rigs/openmanipulator-x.toml --key look_left\n  armature pose rigs/humanoid.toml --clip key_poses --time 1.5 --interp lerp --json"
    )]
    Pose(PoseArgs),
    /// Ping every ID on a bus and list what answers.
    #[command(
        after_help = "Examples:\n  armature scan --port /dev/ttyUSB0\n  armature scan --port /dev/ttyUSB0 --baud 57600 --ids 1-20\n  armature scan --sim --ids 0-20                       # a throw-away virtual bus"
    )]
    Scan(ScanArgs),
    /// List serial ports, marking likely Dynamixel adapters.
    #[command(after_help = "Example:\n  armature ports")]
    Ports,
    /// Turn the torque of a rig's servos on or off.
    #[command(
        after_help = "Examples:\n  armature torque off rigs/openmanipulator-x.toml --port /dev/ttyUSB0\n\nIt needs --port (or --sim, for a throw-away virtual bus). It prints one line per servo \
that acknowledged, and exits 1 if any did not."
    )]
    Torque(TorqueArgs),
    /// Open the interactive terminal viewer of a rig's hierarchy states.
    #[command(
        after_help = "Examples:\n  armature view rigs/humanoid.toml\n  armature view rigs/openmanipulator-x.toml --sim          # stream to virtual servos\n  armature view rigs/openmanipulator-x.toml --port /dev/ttyUSB0\n\nThree states are shown: the base pose, a key pose flipped by hand, and a clip \
controller. The keys are listed on screen. With --port or --sim the edited state's joint \
angles stream to the servos (joint limits and the rig's max_step_ticks apply), and c puts \
where the arm stands into the manual state; torque is held when the viewer ends. It needs a terminal: standard input and output must not be \
redirected."
    )]
    View(ViewArgs),
    /// Draw a pose to an SVG or PNG picture.
    #[command(
        after_help = "Examples:\n  armature render rigs/humanoid.toml --key arms_raised --out arms.png\n  armature render rigs/openmanipulator-x.toml --clip demo --time 2.5 --view side --names --out arm.svg"
    )]
    Render(RenderArgs),
    /// Make a rig file from a robot description.
    #[command(
        subcommand,
        after_help = "Example:\n  armature import urdf arm.urdf --out arm.toml --servo joint1=1:XL430-W250\n\nSee `armature import urdf --help`."
    )]
    Import(ImportCommand),
    /// Solve the joint angles that put an end effector on a point, and print that pose.
    #[command(
        after_help = "Examples:\n  armature reach rigs/openmanipulator-x.toml --effector gripper --to 0.2,0,0.1\n  armature reach rigs/openmanipulator-x.toml --effector gripper --to 0.25,0.05,0.05 --pitch 45 --json\n  armature reach rigs/openmanipulator-x.toml --effector gripper --to 0.2,0,0.1 --port /dev/ttyUSB0\n\nThe target is in object space (the rig's root frame), metres; --pitch is the \
angle of the effector's last link below the horizontal (0 level, 90 pointing down). The \
chain runs from --root (default: the top of the effector's branch) to the effector; on a \
rig with servos only servo channels move, within the servo limits. The solved pose prints \
as `armature pose` prints one (--json: the same object, with a \"reach\" member). Exit 1, \
with the distance, when the target is not reached within --tolerance; nothing is moved \
then. With --port the arm moves there through play's streaming and safety rules: servos \
checked, goals set to where they stand before torque, then a two-keyframe clip from where \
they stand to the solved pose, played once (max_step_ticks and the limits apply), and \
--on-exit at the end."
    )]
    Reach(ReachArgs),
    /// Serve virtual Dynamixel servos on a pseudo-terminal (same options as armature-sim).
    #[command(
        after_help = "Example:\n  armature sim --ids 11,12,13,14,15 --model XM430-W350\n  # then, in another terminal, with the printed path:\n  armature scan --port /dev/pts/4"
    )]
    Sim(armature_sim::SimArgs),
    /// Key poses from the arm itself: move it by hand, Enter keeps each pose.
    #[command(
        after_help = "Examples:\n  armature teach rigs/openmanipulator-x.toml --port /dev/ttyUSB0 --out taught.toml\n  armature teach rigs/openmanipulator-x.toml --port /dev/ttyUSB0 --servos 12,13,14 --out arm.toml --clip wave --duration 0.5\n  printf 'up\\ndown\\n' | armature teach rigs/openmanipulator-x.toml --port /dev/ttyUSB0 --out two.toml\n\nEvery servo is pinged and its model and mode checked before any torque changes. The \
chosen servos go limp (torque off), the others hold where they stand. Each line of input \
keeps the pose the arm is in as a key pose named by the line (an empty line: pose_N); q or \
the end of input finishes. --out gets the rig with the key poses appended and a clip through \
them; its comments and layout are kept, and it is written whole or not at all (an existing \
file only with --force). On exit, also after a fault or a signal, --on-exit hold sets every \
goal to where the servo stands and turns torque on, so the arm neither falls nor jumps; \
release leaves it limp."
    )]
    Teach(crate::teach::TeachArgs),
    /// A clip from a demonstration: sample the arm moved by hand, keep the keyframes needed.
    #[command(
        after_help = "Examples:\n  armature record rigs/openmanipulator-x.toml --port /dev/ttyUSB0 --out rec.toml --duration 5\n  armature record rigs/openmanipulator-x.toml --port /dev/ttyUSB0 --out rec.toml --rate 100 --tolerance 1 --samples rec.csv\n\nThe arm goes limp and every servo's present position is read with one Sync Read at \
--rate, for --duration seconds (without it, until Enter or the end of input; Ctrl-C keeps \
what was recorded). Keyframe reduction keeps the samples that lerp playback needs to stay \
within --tolerance degrees of every sample; each keyframe lasts until the next one's sample \
time. It prints the samples, the keyframes kept and the worst error. A recording with no \
motion beyond the tolerance is written as its single pose. --on-exit as for teach."
    )]
    Record(crate::record::RecordArgs),
}

/// Where the servos are.
#[derive(Args)]
pub struct BusArgs {
    /// Serial port of the servo bus (e.g. /dev/ttyUSB0); without it, a virtual bus.
    #[arg(long, value_name = "PATH")]
    pub port: Option<PathBuf>,
    /// Bus rate in bits per second (default: the rig's, else 1000000).
    #[arg(long, value_name = "BPS", allow_negative_numbers = true, value_parser = baud_arg)]
    pub baud: Option<u32>,
}

/// Step, lerp, smoothstep or cubic.
#[derive(Clone, Copy, ValueEnum)]
pub enum Interp {
    /// Hold each key pose until the next keyframe.
    Step,
    /// Blend linearly between key poses.
    Lerp,
    /// Blend between key poses eased in and out, at rest on each key pose.
    Smoothstep,
    /// A smooth cubic through the key poses (Catmull-Rom, continuous velocity).
    Cubic,
}

impl From<Interp> for InterpolationMode {
    fn from(i: Interp) -> Self {
        match i {
            Interp::Step => InterpolationMode::Step,
            Interp::Lerp => InterpolationMode::Lerp,
            Interp::Smoothstep => InterpolationMode::Smoothstep,
            Interp::Cubic => InterpolationMode::Cubic,
        }
    }
}

/// `armature play`.
#[derive(Args)]
pub struct PlayArgs {
    /// The rig file (TOML).
    pub rig: PathBuf,
    /// The clip to play (default: the rig's first).
    #[arg(long, value_name = "NAME")]
    pub clip: Option<String>,
    /// The bus.
    #[command(flatten)]
    pub bus: BusArgs,
    /// Frames per second, 0.1 to 10000.
    #[arg(
        long,
        default_value_t = 100.0,
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    pub rate: f64,
    /// Seconds of animation to stream (at most 86400).
    #[arg(
        long,
        value_name = "SECONDS",
        conflicts_with = "loops",
        allow_negative_numbers = true
    )]
    pub duration: Option<f64>,
    /// Passes through the clip (default 1), at most 1000000.
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = loops_arg)]
    pub loops: Option<u32>,
    /// How the pose between keyframes is made.
    #[arg(long, value_enum, default_value = "lerp")]
    pub interp: Interp,
    /// What torque does when streaming ends (also after a fault or a signal).
    #[arg(long, value_enum, default_value = "hold")]
    pub on_exit: OnExit,
    /// Write one CSV row per frame (time, goal ticks, present ticks when read).
    #[arg(long, value_name = "FILE.csv")]
    pub log: Option<PathBuf>,
    /// Read present positions every N frames for the tracking error (0: never).
    #[arg(
        long,
        default_value_t = 10,
        value_name = "N",
        allow_negative_numbers = true,
        value_parser = read_every_arg
    )]
    pub read_every: u32,
    /// Stop after this many failed reads of one servo in a row.
    #[arg(
        long,
        default_value_t = 10,
        value_name = "N",
        allow_negative_numbers = true,
        value_parser = missed_reads_arg
    )]
    pub max_missed_reads: u32,
    /// Refuse to start (exit 1) when a servo stands outside its joint limits, instead of
    /// easing it in.
    #[arg(long)]
    pub refuse_outside_limits: bool,
}

/// Which pose `pose` and `render` compute: a key pose, or a clip at a time.
#[derive(Args)]
#[command(group(clap::ArgGroup::new("which").args(["key", "clip"])))]
pub struct PoseSelect {
    /// A key pose by name or index (0 or "base" is the base pose).
    #[arg(long, value_name = "K")]
    pub key: Option<String>,
    /// A clip, sampled at --time.
    #[arg(long, value_name = "NAME", requires = "time")]
    pub clip: Option<String>,
    /// Clip time in seconds.
    #[arg(
        long,
        value_name = "SECONDS",
        requires = "clip",
        allow_negative_numbers = true
    )]
    pub time: Option<f64>,
    /// Interpolation for --clip.
    #[arg(long, value_enum, default_value = "step")]
    pub interp: Interp,
    /// Set channel values, in the rig's units, on top of the pose: JOINT=VALUE for a joint
    /// with one channel, JOINT.CHANNEL=VALUE for any (e.g. joint2=0.5,joint3.rotate_y=-0.2).
    #[arg(long, value_name = "JOINT=VALUE,...", allow_hyphen_values = true)]
    pub angles: Vec<String>,
}

/// `armature pose`.
#[derive(Args)]
pub struct PoseArgs {
    /// The rig file (TOML).
    pub rig: PathBuf,
    /// Which pose.
    #[command(flatten)]
    pub which: PoseSelect,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// `armature reach`.
#[derive(Args)]
pub struct ReachArgs {
    /// The rig file (TOML).
    pub rig: PathBuf,
    /// The joint to put on the target (the end effector).
    #[arg(long, value_name = "JOINT")]
    pub effector: String,
    /// The target in object space, metres: X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub to: String,
    /// The effector's last link's pitch, degrees below the horizontal (-90 to 90).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub pitch: Option<f64>,
    /// Solve from this key pose, by name or index (default: the base pose; with --port,
    /// where the servos stand).
    #[arg(long, value_name = "KEY")]
    pub from: Option<String>,
    /// Solve from these channel values (as `pose --angles`), on top of --from.
    #[arg(long, value_name = "JOINT=VALUE,...", allow_hyphen_values = true)]
    pub angles: Vec<String>,
    /// The chain's first joint (default: the top of the effector's branch).
    #[arg(long, value_name = "JOINT")]
    pub root: Option<String>,
    /// Distance within which the target counts as reached, metres.
    #[arg(
        long,
        default_value_t = 0.001,
        value_name = "M",
        allow_negative_numbers = true
    )]
    pub tolerance: f64,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Move the arm to the solved pose: the servo bus on this serial port.
    #[arg(long, value_name = "PATH")]
    pub port: Option<PathBuf>,
    /// Bus rate in bits per second (default: the rig's).
    #[arg(long, value_name = "BPS", allow_negative_numbers = true, value_parser = baud_arg)]
    pub baud: Option<u32>,
    /// What torque does when the move ends (also after a fault or a signal).
    #[arg(long, value_enum, default_value = "hold")]
    pub on_exit: OnExit,
}

/// `armature view`.
#[derive(Args)]
pub struct ViewArgs {
    /// The rig file (TOML).
    pub rig: PathBuf,
    /// Stream the edited state to the servos on this serial port.
    #[arg(long, value_name = "PATH", conflicts_with = "sim")]
    pub port: Option<PathBuf>,
    /// Stream the edited state to a virtual servo bus with the rig's servos.
    #[arg(long)]
    pub sim: bool,
    /// Bus rate in bits per second (default: the rig's).
    #[arg(long, value_name = "BPS", allow_negative_numbers = true, value_parser = baud_arg)]
    pub baud: Option<u32>,
    /// The view to start with.
    #[arg(long, value_enum, default_value = "front")]
    pub view: ViewDir,
    /// Start the clip state in this interpolation (i toggles it with step; default: step,
    /// toggling with lerp).
    #[arg(long, value_enum)]
    pub interp: Option<Interp>,
    /// Frames per second of the viewer (and of streaming), 1 to 240.
    #[arg(
        long,
        default_value_t = 30.0,
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    pub rate: f64,
}

/// `armature render`.
#[derive(Args)]
pub struct RenderArgs {
    /// The rig file (TOML).
    pub rig: PathBuf,
    /// Which pose.
    #[command(flatten)]
    pub which: PoseSelect,
    /// Where the camera looks from.
    #[arg(long, value_enum, default_value = "front")]
    pub view: ViewDir,
    /// Write joint names next to the joints.
    #[arg(long)]
    pub names: bool,
    /// The picture to write: FILE.svg, or FILE.png for a PNG.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `armature scan`.
#[derive(Args)]
pub struct ScanArgs {
    /// Serial port of the servo bus.
    #[arg(
        long,
        value_name = "PATH",
        required_unless_present = "sim",
        conflicts_with = "sim"
    )]
    pub port: Option<PathBuf>,
    /// Scan a throw-away virtual bus (servos 1..=5) instead of a port.
    #[arg(long)]
    pub sim: bool,
    /// Bus rate in bits per second.
    #[arg(
        long,
        default_value_t = 1_000_000,
        value_name = "BPS",
        allow_negative_numbers = true,
        value_parser = baud_arg
    )]
    pub baud: u32,
    /// IDs to ping: a range "A-B" or a list "1,2,5", within 0..=252.
    #[arg(
        long,
        default_value = "0-252",
        value_name = "IDS",
        allow_negative_numbers = true
    )]
    pub ids: String,
}

/// What `armature import` reads.
#[derive(Subcommand)]
pub enum ImportCommand {
    /// Import a URDF's kinematic tree as a rig file.
    #[command(
        after_help = "Examples:\n  armature import urdf koch.urdf --out rigs/koch.toml \\\n      --servo joint_1=1:XL430-W250 --servo joint_2=2:XL430-W250 --servo joint_3=3:XL330-M288\n  armature import urdf arm.urdf --out arm.toml --root base_link --tip tool0\n\nOne rig joint per URDF joint, named after it; fixed joints have no channels. Angles are \
radians, and a channel's value is the URDF joint position, axis sign included, so \
`armature pose RIG --angles JOINT=q,...` matches the URDF's forward kinematics. Each --servo \
maps a revolute or continuous joint to a servo: tick 2048 at the URDF's zero, the direction \
from the axis's sign, the limits from the URDF. Only the kinematics are read; meshes need not \
exist. A malformed URDF, a floating or planar joint, or more joints than a rig holds is \
refused (exit 2), naming the place."
    )]
    Urdf(ImportUrdfArgs),
}

/// `armature import urdf`.
#[derive(Args)]
pub struct ImportUrdfArgs {
    /// The URDF file (xacro files must be expanded first).
    pub urdf: PathBuf,
    /// The rig file to write.
    #[arg(long, value_name = "RIG.toml")]
    pub out: PathBuf,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
    /// The rig's name (default: the URDF's robot name).
    #[arg(long, value_name = "NAME")]
    pub name: Option<String>,
    /// Map a joint to a servo, JOINT=ID:MODEL (e.g. joint_1=1:XL430-W250); repeat per servo.
    #[arg(long = "servo", value_name = "JOINT=ID:MODEL")]
    pub servos: Vec<String>,
    /// The link the rig stands on (default: the URDF's root link).
    #[arg(long, value_name = "LINK")]
    pub root: Option<String>,
    /// Import only the joints on the way from the root to this link; repeat for more.
    #[arg(long = "tip", value_name = "LINK")]
    pub tips: Vec<String>,
}

/// On or off.
#[derive(Clone, Copy, ValueEnum)]
pub enum OnOff {
    /// Torque on.
    On,
    /// Torque off.
    Off,
}

/// `armature torque`.
#[derive(Args)]
pub struct TorqueArgs {
    /// On or off.
    #[arg(value_enum)]
    pub state: OnOff,
    /// The rig file (TOML).
    pub rig: PathBuf,
    /// Serial port of the servo bus.
    #[arg(
        long,
        value_name = "PATH",
        required_unless_present = "sim",
        conflicts_with = "sim"
    )]
    pub port: Option<PathBuf>,
    /// Use a throw-away virtual bus with the rig's servos instead of a port.
    #[arg(long)]
    pub sim: bool,
    /// Bus rate in bits per second (default: the rig's).
    #[arg(long, value_name = "BPS", allow_negative_numbers = true, value_parser = baud_arg)]
    pub baud: Option<u32>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(s: &str) -> Result<Vec<u8>, String> {
        parse_ids(s)
            .map(|v| v.into_iter().map(ServoId::get).collect())
            .map_err(|e| e.0)
    }

    #[test]
    fn id_lists_are_strict() {
        assert_eq!(ids("1,2,5"), Ok(vec![1, 2, 5]));
        assert_eq!(ids("250-252").unwrap(), vec![250, 251, 252]);
        assert!(ids("254-254").unwrap_err().contains("broadcast"));
        assert!(ids("11,254")
            .unwrap_err()
            .contains("ID 254 is out of range"));
        assert!(ids("0-300")
            .unwrap_err()
            .contains("ID 300 is out of range (0..=252"));
        assert!(ids("1,,2").unwrap_err().contains("empty item"));
        assert!(ids("11,11").unwrap_err().contains("ID 11 is given twice"));
        assert!(ids("5-3").unwrap_err().contains("runs backwards"));
        assert!(ids("x").unwrap_err().contains("'x' is not an ID"));
        assert!(ids("").unwrap_err().contains("no IDs"));
        assert!(ids("99999999999999999999")
            .unwrap_err()
            .contains("ID 99999999999999999999 is out of range"));
    }

    #[test]
    fn numbers_are_checked_for_range_not_only_sign() {
        assert!(check_rate(1e-9, MIN_RATE_HZ, MAX_RATE_HZ).is_err());
        assert!(check_rate(f64::NAN, MIN_RATE_HZ, MAX_RATE_HZ).is_err());
        assert!(check_rate(0.1, MIN_RATE_HZ, MAX_RATE_HZ).is_ok());
        assert!(check_duration(1e30).unwrap_err().0.contains("1e30 s"));
        assert!(check_duration(0.0).is_err());
        assert!(loops_arg("0").is_err());
        assert!(loops_arg("-1")
            .unwrap_err()
            .contains("give 1 to 1000000 passes"));
        assert!(loops_arg("99999999999999999999999").is_err());
        assert_eq!(loops_arg(" 3 "), Ok(3));
        assert!(loops_arg("2.5").unwrap_err().contains("not a whole number"));
        assert_eq!(read_every_arg("0"), Ok(0));
        assert!(missed_reads_arg("0").is_err());
        assert!(check_time(1e300)
            .unwrap_err()
            .0
            .contains("1e300 s is out of range"));
        assert!(check_time(-2.5).is_ok());
        assert!(baud_arg("0").unwrap_err().contains("one of 9600, 57600"));
        assert!(baud_arg("-1").is_err());
        assert!(baud_arg("99999999999").is_err());
        assert_eq!(baud_arg("57600"), Ok(57_600));
    }

    #[test]
    fn pictures_are_svg_or_png() {
        assert_eq!(
            picture_format(Path::new("a.PNG")).unwrap(),
            PictureFormat::Png
        );
        assert_eq!(
            picture_format(Path::new("a.svg")).unwrap(),
            PictureFormat::Svg
        );
        assert!(picture_format(Path::new("a.jpg")).is_err());
        assert!(picture_format(Path::new("a")).is_err());
    }
}
