//! The `armature` command: load a rig, inspect its poses, and stream its clips to Dynamixel
//! servos (or to the built-in virtual servo bus when no port is given).
//!
//! Exit codes: 0 success; 1 a failure while running (bus fault, missing servo, a write
//! that failed); 2 bad input (arguments, rig file); 128 + the signal's number (130, 143,
//! 129) after SIGINT, SIGTERM or SIGHUP. Once torque is on, every way out of `play` and
//! `view` runs the exit policy first.

use armature::bus::{BusError, SerialBus};
use armature::buses::OpenBuses;
use armature::cli::{self, ArgError, Cli, Command};
use armature::clock::SystemClock;
use armature::csv_log::CsvLog;
use armature::inspect::{self, PoseChoice};
use armature::rig::Rig;
use armature::signals::Stop;
use armature::stream::{self, Bus, OnExit, PlayLength, PlayOptions, StopReason};
use armature::view::{self, ViewBus, ViewEnd, ViewOptions};
use armature::virtual_bus::{self, OpenError};
use armature::{ports, progress};
use armature_core::dynamixel::bus::ServoBus as _;
use clap::Parser;
use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;

/// Exit code for bad input (clap uses it for usage errors too).
const EXIT_INPUT: u8 = 2;
/// Exit code for failures while running.
const EXIT_FAILURE: u8 = 1;

/// A failure with the exit code it deserves.
struct Failure {
    code: u8,
    message: String,
}

impl Failure {
    fn input(error: impl Into<anyhow::Error>) -> Failure {
        Failure::with(EXIT_INPUT, error.into())
    }

    fn run(error: impl Into<anyhow::Error>) -> Failure {
        Failure::with(EXIT_FAILURE, error.into())
    }

    fn with(code: u8, error: anyhow::Error) -> Failure {
        Failure {
            code,
            message: armature::join_causes(error.chain().map(|e| e.to_string())),
        }
    }

    /// A bus that could not be had: bad input when the port or rate is plainly wrong.
    fn open(error: OpenError) -> Failure {
        let input = matches!(
            &error,
            OpenError::Bus(
                BusError::UnsupportedBaud { .. }
                    | BusError::NotASerialPort { .. }
                    | BusError::NoSuchPort { .. }
            ) | OpenError::Buses(_)
        );
        if input {
            Failure::input(error)
        } else {
            Failure::run(error)
        }
    }
}

/// Standard output, whose failures (a closed pipe, a full disk) are errors, not panics.
fn out(text: &str) -> Result<(), Failure> {
    let mut o = std::io::stdout().lock();
    o.write_all(text.as_bytes())
        .and_then(|()| o.flush())
        .map_err(stdout_failed)
}

fn stdout_failed(e: std::io::Error) -> Failure {
    Failure::run(anyhow::Error::new(e).context("cannot write to standard output"))
}

/// A line on standard error; a closed stderr is ignored (there is nowhere left to say it).
fn note(text: &str) {
    let _ = writeln!(std::io::stderr(), "armature: {text}");
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage(&e),
    };
    let result = match cli.command {
        Command::Play(a) => play(a),
        Command::Pose(a) => pose(a),
        Command::Scan(a) => scan(a),
        Command::Ports => list_ports(),
        Command::Torque(a) => torque(a),
        Command::View(a) => view(a),
        Command::Render(a) => render(a),
        Command::Import(a) => import(a),
        Command::Reach(a) => reach(a),
        Command::Sim(a) => sim(a),
        Command::Teach(a) => teach(a),
        Command::Record(a) => record(a),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(f) => {
            note(&format!("error: {}", f.message));
            ExitCode::from(f.code)
        }
    }
}

/// What clap has to say instead of running a command: help and the version (exit 0, or 1
/// when standard output cannot take them), or a usage error (exit 2).
fn usage(e: &clap::Error) -> ExitCode {
    let printed = e.print().and_then(|()| std::io::stdout().flush());
    match printed {
        Err(err) if !e.use_stderr() => {
            let f = stdout_failed(err);
            note(&format!("error: {}", f.message));
            ExitCode::from(f.code)
        }
        _ => ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(EXIT_INPUT)),
    }
}

fn load_rig(path: &Path) -> Result<Rig, Failure> {
    Rig::load(path).map_err(Failure::input)
}

fn input(e: ArgError) -> Failure {
    Failure::input(e)
}

/// Refuses a rig without servos for a command that drives them: bad input, found before
/// any port is opened.
fn need_servos(rig: &Rig, path: &Path) -> Result<(), Failure> {
    if rig.servo_map.is_empty() {
        return Err(Failure::input(anyhow::anyhow!(
            "{}: the rig has no servos to drive (add [[servos]] to it)",
            path.display()
        )));
    }
    Ok(())
}

/// The clip called `name`, or a message listing the ones there are.
fn clip_named(rig: &Rig, name: &str) -> Result<armature_core::clip::ClipIndex, Failure> {
    rig.clip_index(name).ok_or_else(|| {
        let names = rig.clip_names();
        Failure::input(if names.is_empty() {
            anyhow::anyhow!("unknown clip '{name}' (the rig has no clips)")
        } else {
            anyhow::anyhow!("unknown clip '{name}' (the rig has: {})", names.join(", "))
        })
    })
}

/// The exit policy, kept armed from torque on until it has run: dropping it (an early
/// return, a panic while unwinding) applies it.
struct Armed<'b, 'r> {
    bus: &'b mut SerialBus,
    rig: &'r Rig,
    on_exit: OnExit,
    done: bool,
}

impl Armed<'_, '_> {
    fn bus(&mut self) -> &mut Bus<'static> {
        self.bus
    }

    /// Runs the policy now; says what it did.
    fn apply(&mut self) -> stream::ExitPolicyReport {
        self.done = true;
        stream::apply_exit_policy(self.bus, self.rig, self.on_exit)
    }
}

/// [`Armed`] over every bus of a rig (`play`).
struct ArmedBuses<'b, 'r> {
    buses: &'b mut OpenBuses,
    rig: &'r Rig,
    on_exit: OnExit,
    done: bool,
}

impl ArmedBuses<'_, '_> {
    /// Runs the policy now on every bus; says what it did.
    fn apply(&mut self) -> stream::ExitPolicyReport {
        self.done = true;
        self.buses.apply_exit_policy(self.rig, self.on_exit)
    }
}

impl Drop for ArmedBuses<'_, '_> {
    fn drop(&mut self) {
        if !self.done {
            let report = self.apply();
            note(&report.text);
        }
    }
}

impl Drop for Armed<'_, '_> {
    fn drop(&mut self) {
        if !self.done {
            let report = self.apply();
            note(&report.text);
        }
    }
}

fn play(a: cli::PlayArgs) -> Result<u8, Failure> {
    let rate = cli::check_rate(a.rate, cli::MIN_RATE_HZ, cli::MAX_RATE_HZ).map_err(input)?;
    let length = match (a.duration, a.loops) {
        (Some(d), _) => PlayLength::Seconds(cli::check_duration(d).map_err(input)?),
        (None, Some(n)) => PlayLength::Loops(n),
        (None, None) => PlayLength::Loops(1),
    };
    let rig = load_rig(&a.rig)?;
    need_servos(&rig, &a.rig)?;
    let clip = match &a.clip {
        Some(name) => clip_named(&rig, name)?,
        None if rig.clips.is_empty() => {
            return Err(Failure::input(anyhow::anyhow!(
                "{}: the rig has no clips",
                a.rig.display()
            )))
        }
        None => armature_core::clip::ClipIndex(0),
    };
    let frames = stream::planned_frames(&rig, clip, rate, length).map_err(Failure::input)?;
    let clip_name = rig
        .clip_names()
        .get(clip.get())
        .cloned()
        .unwrap_or_default();
    // Everything that can fail without the arm is done before the arm is touched.
    let mut log = match &a.log {
        Some(p) => Some(CsvLog::create(p, &rig.servo_ids()).map_err(Failure::input)?),
        None => None,
    };
    let stop = Stop::on_signals()
        .map_err(|e| Failure::run(anyhow::Error::new(e).context("cannot handle signals")))?;
    let mut buses =
        OpenBuses::open(&rig, a.bus.port.as_deref(), a.bus.baud).map_err(Failure::open)?;
    out(&format!(
        "armature: playing clip '{clip_name}' of rig '{}' on {} servos at {} Hz via {}\n",
        rig.name,
        rig.servo_map.len(),
        cli::number(rate),
        buses.describe()
    ))?;
    let present = buses.check_servos(&rig).map_err(Failure::run)?;
    let delays = buses.return_delays_us().map_err(Failure::run)?;
    buses
        .check_wire(rate, a.read_every, &delays)
        .map_err(Failure::input)?;
    let outside = stream::outside_limits(&rig, &present).map_err(Failure::run)?;
    if a.refuse_outside_limits && !outside.is_empty() {
        return Err(Failure::run(stream::StreamError::OutsideLimits(outside)));
    }
    for line in &outside {
        note(line);
    }
    if let Some(signal) = stop.signal() {
        note(&format!(
            "{} ({}) before torque went on; nothing was moved",
            signal.verb(),
            signal.name()
        ));
        return Ok(signal.exit_code());
    }
    let mut armed = ArmedBuses {
        buses: &mut buses,
        rig: &rig,
        on_exit: a.on_exit,
        done: false,
    };
    if let Err(e) = armed.buses.enable_torque(&present) {
        let report = armed.apply();
        note(&report.text);
        return Err(Failure::run(e));
    }
    out(&format!(
        "armature: {} servos answered, models and modes checked, goals set to where they stand, torque on\n",
        rig.servo_map.len()
    ))?;
    let opts = PlayOptions {
        clip,
        rate_hz: rate,
        length,
        interpolation: a.interp.into(),
        on_exit: a.on_exit,
        read_every: a.read_every,
        max_missed_reads: a.max_missed_reads,
    };
    let before = armed.buses.counters();
    let bar = progress::bar(frames);
    let summary = armed.buses.stream(
        &rig,
        &opts,
        &present,
        &stop,
        &SystemClock,
        log.as_mut(),
        &mut |f| {
            progress::update(&bar, f);
            Ok(())
        },
    );
    // stream() has applied the policy, whatever stopped it.
    armed.done = true;
    bar.finish_and_clear();
    let after = armed.buses.counters();
    let wire = progress::WireBytes {
        written: after.bytes_written - before.bytes_written,
        sync_write: after.sync_write_bytes - before.sync_write_bytes,
    };
    drop(armed);
    let printed = out(&format!(
        "{}\n",
        progress::summary_text(&summary, rig.servo_map.len(), wire)
    ));
    drop(buses);
    let policy_failed = !summary.exit_policy.reached_all;
    match summary.reason {
        StopReason::Finished => {
            printed?;
            Ok(if policy_failed { EXIT_FAILURE } else { 0 })
        }
        StopReason::Signal(signal) => {
            note(&format!(
                "{}; {} (after {})",
                signal.verb(),
                summary.exit_policy.text,
                signal.name()
            ));
            Ok(signal.exit_code())
        }
        StopReason::Fault(e) => {
            note(&format!("streaming stopped: {}", summary.exit_policy.text));
            Err(Failure::run(e))
        }
    }
}

/// The pose a `pose` or `render` command asks for (the base pose when none is named), with
/// any `--angles` on top.
fn pose_choice(rig: &Rig, which: &cli::PoseSelect) -> Result<PoseChoice, Failure> {
    Ok(match (&which.key, &which.clip, which.time) {
        (Some(k), _, _) => PoseChoice::Key(inspect::resolve_key(rig, k).map_err(Failure::input)?),
        (None, Some(c), Some(t)) => {
            let time_s = cli::check_time(t).map_err(input)?;
            clip_named(rig, c)?;
            PoseChoice::Clip {
                name: c.clone(),
                time_s: f64::from(time_s),
                mode: which.interp.into(),
            }
        }
        _ => PoseChoice::Key(armature_core::pool::PoseIndex::BASE),
    })
    .and_then(|choice| with_angles(rig, choice, &which.angles))
}

/// `--angles` on top of a pose choice.
fn with_angles(rig: &Rig, choice: PoseChoice, angles: &[String]) -> Result<PoseChoice, Failure> {
    if angles.is_empty() {
        return Ok(choice);
    }
    let values = inspect::parse_values(rig, angles).map_err(Failure::input)?;
    Ok(PoseChoice::Set {
        on: Box::new(choice),
        values,
    })
}

/// `armature import urdf`: the rig written through a temporary file, then a summary.
fn import(a: cli::ImportCommand) -> Result<u8, Failure> {
    use armature::urdf::{self, ImportError, ImportOptions};
    let cli::ImportCommand::Urdf(a) = a;
    let fail = |e: ImportError| {
        if e.is_input() {
            Failure::input(e)
        } else {
            Failure::run(e)
        }
    };
    if !a.force && a.out.exists() {
        return Err(fail(ImportError::Exists(a.out.clone())));
    }
    let servos = a
        .servos
        .iter()
        .map(|s| urdf::parse_servo(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(fail)?;
    let opts = ImportOptions {
        root: a.root.clone(),
        tips: a.tips.clone(),
        servos,
        name: a.name.clone(),
    };
    let imported = urdf::import_file(&a.urdf, &opts).map_err(fail)?;
    urdf::write_rig(&a.out, &imported.text, a.force).map_err(fail)?;
    let kinds: Vec<String> = imported
        .kinds
        .iter()
        .map(|(k, n)| format!("{n} {k}"))
        .collect();
    let mut text = format!(
        "wrote {}: rig '{}' on link '{}', {} joints ({}), {} servos, Euler order {}\n",
        a.out.display(),
        imported.name,
        imported.root,
        imported.joints,
        kinds.join(", "),
        imported.servos,
        imported.euler_order
    );
    if !imported.turned.is_empty() {
        text.push_str(&format!(
            "frames turned against the URDF's to keep their channels exact: {}\n",
            imported.turned.join(", ")
        ));
    }
    if !imported.helpers.is_empty() {
        text.push_str(&format!(
            "fixed nodes added for prismatic axes: {}\n",
            imported.helpers.join(", ")
        ));
    }
    out(&text)?;
    for n in &imported.notes {
        note(n);
    }
    Ok(0)
}

fn pose(a: cli::PoseArgs) -> Result<u8, Failure> {
    let rig = load_rig(&a.rig)?;
    let choice = pose_choice(&rig, &a.which)?;
    let (report, _) = inspect::compute(&rig, &choice).map_err(Failure::input)?;
    if a.json {
        let text = serde_json::to_string_pretty(&report).map_err(Failure::run)?;
        out(&format!("{text}\n"))?;
    } else {
        out(&inspect::table(&report))?;
    }
    Ok(0)
}

fn view(a: cli::ViewArgs) -> Result<u8, Failure> {
    let rate = cli::check_rate(a.rate, 1.0, cli::MAX_VIEW_RATE_HZ).map_err(input)?;
    let rig = load_rig(&a.rig)?;
    // The rig and the terminal before the servos: a viewer that cannot run must not enable
    // torque.
    view::App::new(&rig, a.view).map_err(Failure::input)?;
    if a.port.is_some() || a.sim {
        need_servos(&rig, &a.rig)?;
    }
    view::check_terminal().map_err(Failure::input)?;
    let stop = Stop::on_signals()
        .map_err(|e| Failure::run(anyhow::Error::new(e).context("cannot handle signals")))?;
    let mut opts = ViewOptions {
        rate_hz: rate,
        view: a.view,
        interp: a.interp.map(Into::into),
        stop: stop.clone(),
        ..ViewOptions::default()
    };
    let end = if a.port.is_none() && !a.sim {
        view::run_view(&rig, opts).map_err(Failure::run)?
    } else {
        let baud = a.baud.unwrap_or(rig.baud);
        let (mut bus, virt) =
            virtual_bus::open(&rig, a.port.as_deref(), baud).map_err(Failure::open)?;
        let present = stream::check_servos(&mut bus, &rig).map_err(Failure::run)?;
        let target = match &virt {
            Some(_) => format!("{} (virtual)", bus.path().display()),
            None => bus.path().display().to_string(),
        };
        let mut armed = Armed {
            bus: &mut bus,
            rig: &rig,
            on_exit: OnExit::Hold,
            done: false,
        };
        if let Err(e) = stream::enable_torque(armed.bus(), &rig, &present) {
            note(&armed.apply().text);
            return Err(Failure::run(e));
        }
        opts.bus = Some(ViewBus {
            bus: &mut *armed.bus,
            present,
            target,
        });
        let result = view::run_view(&rig, opts);
        note(&armed.apply().text);
        drop(armed);
        drop(virt);
        result.map_err(Failure::run)?
    };
    Ok(match end {
        ViewEnd::Quit => 0,
        ViewEnd::Signal(s) => s.exit_code(),
    })
}

fn render(a: cli::RenderArgs) -> Result<u8, Failure> {
    let format = cli::picture_format(&a.out).map_err(input)?;
    let rig = load_rig(&a.rig)?;
    let choice = pose_choice(&rig, &a.which)?;
    armature::render::render(&rig, &choice, a.view, a.names, &a.out, format).map_err(|e| {
        use armature::render::RenderError;
        use std::io::ErrorKind as K;
        // A pose the rig cannot give, or an --out nobody can write to, is bad input; a
        // disk that fills up while writing is a failure.
        let input = match &e {
            RenderError::Pose(_) => true,
            RenderError::Write { source, .. } => matches!(
                source.kind(),
                K::NotFound
                    | K::PermissionDenied
                    | K::IsADirectory
                    | K::NotADirectory
                    | K::ReadOnlyFilesystem
            ),
            _ => false,
        };
        if input {
            Failure::input(e)
        } else {
            Failure::run(e)
        }
    })?;
    out(&format!("wrote {}\n", a.out.display()))?;
    Ok(0)
}

/// `armature reach`: solve, print the pose, and with `--port` move there as `play` would.
fn reach(a: cli::ReachArgs) -> Result<u8, Failure> {
    use armature::reach as r;
    use armature_core::kinematics::reach::ReachTarget;
    let to = cli::parse_point(&a.to).map_err(input)?;
    let pitch = a.pitch.map(cli::check_pitch).transpose().map_err(input)?;
    let tolerance = cli::check_tolerance(a.tolerance).map_err(input)?;
    let rig = load_rig(&a.rig)?;
    let joint = |flag: &str, name: &str| {
        rig.hierarchy.index_of(name).ok_or_else(|| {
            Failure::input(anyhow::anyhow!(
                "{flag} {name}: the rig has no joint '{name}' (its joints: {})",
                rig.joint_names().join(", ")
            ))
        })
    };
    let effector = joint("--effector", &a.effector)?;
    let root = match &a.root {
        Some(name) => joint("--root", name)?,
        None => r::top_of(rig.hierarchy, effector),
    };
    let chain = r::chain(&rig.pool, &rig.servo_map, root, effector).map_err(|e| {
        Failure::input(anyhow::anyhow!(
            "--effector {}: {}",
            a.effector,
            r::chain_error_text(rig.hierarchy, !rig.servo_map.is_empty(), &e)
        ))
    })?;
    // Checked above to be finite and in range, so core takes them.
    let mut target = ReachTarget::new(to.map(|v| v as f32))
        .map_err(|e| Failure::input(anyhow::anyhow!("--to {}: {e}", a.to)))?;
    if let Some(p) = pitch {
        target = target
            .with_pitch(p as f32)
            .map_err(|e| Failure::input(anyhow::anyhow!("--pitch: {e}")))?;
    }
    let from = match &a.from {
        Some(k) => Some(PoseChoice::Key(
            inspect::resolve_key(&rig, k).map_err(Failure::input)?,
        )),
        None => None,
    };
    let values = inspect::parse_values(&rig, &a.angles).map_err(Failure::input)?;
    let given = from.is_some() || !values.is_empty();
    let start_choice = {
        let on = from.unwrap_or(PoseChoice::Key(armature_core::pool::PoseIndex::BASE));
        if values.is_empty() {
            on
        } else {
            PoseChoice::Set {
                on: Box::new(on),
                values,
            }
        }
    };
    let start = inspect::state_for(&rig, &start_choice).map_err(Failure::input)?;
    let print =
        |state: &armature_core::state::HierarchyState<'static, { armature::rig::MAX_JOINTS }>,
         summary: &r::Summary|
         -> Result<(), Failure> {
            let report = inspect::report(&rig, state);
            if a.json {
                #[derive(serde::Serialize)]
                struct Json<'a> {
                    #[serde(flatten)]
                    pose: &'a inspect::PoseReport,
                    reach: &'a r::Summary,
                }
                let text = serde_json::to_string_pretty(&Json {
                    pose: &report,
                    reach: summary,
                })
                .map_err(Failure::run)?;
                out(&format!("{text}\n"))
            } else {
                out(&format!(
                    "{}\n{}\n",
                    inspect::table(&report),
                    r::summary_text(summary)
                ))
            }
        };
    let Some(port) = &a.port else {
        let (state, summary) = r::solve(&rig.pool, &chain, &start, &target, tolerance);
        print(&state, &summary)?;
        if !summary.reached {
            return Err(Failure::run(anyhow::anyhow!(
                "{}",
                r::unreached_text(&summary)
            )));
        }
        return Ok(0);
    };

    // With the arm: where the servos stand first (nothing is moved to find out).
    if rig.servo_map.is_empty() {
        return Err(Failure::input(anyhow::anyhow!(
            "{}: the rig has no servos to move",
            a.rig.display()
        )));
    }
    let stop = Stop::on_signals()
        .map_err(|e| Failure::run(anyhow::Error::new(e).context("cannot handle signals")))?;
    let baud = a.baud.unwrap_or(rig.baud);
    let (mut bus, virt) =
        virtual_bus::open(&rig, Some(port.as_path()), baud).map_err(Failure::open)?;
    let present = stream::check_servos(&mut bus, &rig).map_err(Failure::run)?;
    let outside = stream::outside_limits(&rig, &present).map_err(Failure::run)?;
    for line in &outside {
        note(line);
    }
    // Without --from or --angles the solve starts where the arm is: the smallest move.
    let start = if given {
        start
    } else {
        let mut s = start;
        let sample = r::present_sample(&rig, &present, s.sample().spatial_poses);
        s.sample_mut().spatial_poses.copy_from_slice(&sample);
        s.concat(&rig.pool).map_err(Failure::run)?;
        s.convert(rig.pool.euler_order());
        s.forward_kinematics();
        s
    };
    let (state, summary) = r::solve(&rig.pool, &chain, &start, &target, tolerance);
    print(&state, &summary)?;
    if !summary.reached {
        return Err(Failure::run(anyhow::anyhow!(
            "{}; nothing was moved",
            r::unreached_text(&summary)
        )));
    }
    let from_sample = r::present_sample(&rig, &present, start.sample().spatial_poses);
    let to_sample = state.sample().spatial_poses.to_vec();
    let (rig, seconds) = r::into_move(rig, &from_sample, &to_sample).map_err(Failure::run)?;
    if let Some(signal) = stop.signal() {
        note(&format!(
            "{} ({}) before torque went on; nothing was moved",
            signal.verb(),
            signal.name()
        ));
        return Ok(signal.exit_code());
    }
    let mut armed = Armed {
        bus: &mut bus,
        rig: &rig,
        on_exit: a.on_exit,
        done: false,
    };
    if let Err(e) = stream::enable_torque(armed.bus(), &rig, &present) {
        let report = armed.apply();
        note(&report.text);
        return Err(Failure::run(e));
    }
    note(&format!(
        "moving {} servos to the solved pose over {} s",
        rig.servo_map.len(),
        cli::number((seconds * 100.0).round() / 100.0)
    ));
    let opts = PlayOptions {
        clip: armature_core::clip::ClipIndex(0),
        rate_hz: 100.0,
        length: PlayLength::Loops(1),
        interpolation: armature_core::state::InterpolationMode::Lerp,
        on_exit: a.on_exit,
        read_every: 10,
        max_missed_reads: 10,
    };
    let summary = stream::stream(
        armed.bus(),
        &rig,
        &opts,
        &present,
        &stop,
        &SystemClock,
        None,
        &mut |_| Ok(()),
    );
    // stream() has applied the policy, whatever stopped it.
    armed.done = true;
    drop(armed);
    drop(bus);
    drop(virt);
    note(&format!(
        "{} frames sent; {}",
        summary.frames_sent, summary.exit_policy.text
    ));
    let policy_failed = !summary.exit_policy.reached_all;
    match summary.reason {
        StopReason::Finished => Ok(if policy_failed { EXIT_FAILURE } else { 0 }),
        StopReason::Signal(signal) => {
            note(&format!("{} (after {})", signal.verb(), signal.name()));
            Ok(signal.exit_code())
        }
        StopReason::Fault(e) => Err(Failure::run(e)),
    }
}

fn scan(a: cli::ScanArgs) -> Result<u8, Failure> {
    let ids = cli::parse_ids(&a.ids).map_err(input)?;
    let sim = if a.sim {
        let config = armature_sim::BusConfig::new(
            &[1, 2, 3, 4, 5],
            &armature_core::dynamixel::control_table::XM430_W350,
        )
        .map_err(Failure::run)?
        .with_baud(a.baud);
        Some(armature_sim::VirtualBus::start(config).map_err(Failure::run)?)
    } else {
        None
    };
    let path = match (&sim, &a.port) {
        (Some(s), _) => s.path().to_path_buf(),
        (None, Some(p)) => p.clone(),
        (None, None) => {
            return Err(Failure::input(anyhow::anyhow!(
                "scan needs --port PATH (or --sim)"
            )))
        }
    };
    let mut bus = SerialBus::open(&path, a.baud).map_err(|e| Failure::open(OpenError::Bus(e)))?;
    let virtual_note = if sim.is_some() {
        " (a throw-away virtual bus, not real servos)"
    } else {
        ""
    };
    out(&format!(
        "scanning {} IDs on {}{virtual_note} at {} bps\n",
        ids.len(),
        path.display(),
        a.baud
    ))?;
    let found = bus.scan(ids).map_err(Failure::run)?;
    if found.is_empty() {
        out("no servo answered (check power, wiring and --baud; new servos answer at 57600 bps as ID 1)\n")?;
        return Ok(EXIT_FAILURE);
    }
    let mut text = format!(
        "{:>4}  {:<12} {:>6}  {:>8}\n",
        "id", "model", "number", "firmware"
    );
    for (id, p, alert) in &found {
        let name = armature_core::dynamixel::control_table::Model::from_number(p.model)
            .map_or("unknown", |m| m.name);
        let alert = if *alert {
            "  (alert: hardware error latched)"
        } else {
            ""
        };
        text.push_str(&format!(
            "{:>4}  {:<12} {:>6}  {:>8}{alert}\n",
            id.get(),
            name,
            p.model.0,
            p.firmware
        ));
    }
    out(&text)?;
    Ok(0)
}

fn list_ports() -> Result<u8, Failure> {
    let list = ports::list().map_err(Failure::run)?;
    out(&ports::describe(&list))?;
    Ok(0)
}

fn torque(a: cli::TorqueArgs) -> Result<u8, Failure> {
    let rig = load_rig(&a.rig)?;
    need_servos(&rig, &a.rig)?;
    let baud = a.baud.unwrap_or(rig.baud);
    let port = if a.sim { None } else { a.port.as_deref() };
    if port.is_none() && !a.sim {
        return Err(Failure::input(anyhow::anyhow!(
            "torque needs --port PATH (or --sim for a throw-away virtual bus)"
        )));
    }
    let (mut bus, virt) = virtual_bus::open(&rig, port, baud).map_err(Failure::open)?;
    if virt.is_some() {
        out(&format!(
            "armature: a throw-away virtual bus at {}: no real servo is changed\n",
            bus.path().display()
        ))?;
    }
    let on = matches!(a.state, cli::OnOff::On);
    let mut failed = 0;
    let mut text = String::new();
    for id in rig.servo_ids() {
        match bus.set_torque(id, on) {
            Ok(()) => text.push_str(&format!(
                "servo {id}: torque {}\n",
                if on { "on" } else { "off" }
            )),
            Err(e) => {
                failed += 1;
                note(&armature::error_text(&e));
            }
        }
    }
    out(&text)?;
    if failed > 0 {
        note(&format!(
            "{failed} of {} servos did not acknowledge",
            rig.servo_map.len()
        ));
    }
    Ok(if failed == 0 { 0 } else { EXIT_FAILURE })
}

fn sim(a: armature_sim::SimArgs) -> Result<u8, Failure> {
    let config = a.to_config().map_err(Failure::input)?;
    let stop = Stop::on_signals()
        .map_err(|e| Failure::run(anyhow::Error::new(e).context("cannot handle signals")))?;
    let bus = armature_sim::VirtualBus::start(config).map_err(Failure::run)?;
    out(&format!("{}\n", bus.path().display()))?;
    note(&format!(
        "virtual servos on {}; Ctrl-C to stop",
        bus.path().display()
    ));
    let signal = loop {
        if let Some(s) =
            stop.sleep_until(std::time::Instant::now() + std::time::Duration::from_secs(3600))
        {
            break s;
        }
    };
    drop(bus);
    // A signal is how the simulator is meant to stop: a clean exit.
    note(&format!("{}: virtual servos stopped", signal.name()));
    Ok(0)
}

/// A teach or record failure with its exit code.
fn authored(e: armature::author::AuthorError) -> Failure {
    let code = e.code();
    match e {
        armature::author::AuthorError::Input(e) | armature::author::AuthorError::Run(e) => {
            Failure::with(code, e)
        }
    }
}

/// The signals, then the port: what teach and record need once their checks have passed.
fn arm(port: &Path, baud: u32) -> Result<(Stop, SerialBus), Failure> {
    let stop = Stop::on_signals()
        .map_err(|e| Failure::run(anyhow::Error::new(e).context("cannot handle signals")))?;
    let bus = SerialBus::open(port, baud).map_err(|e| Failure::open(OpenError::Bus(e)))?;
    Ok((stop, bus))
}

fn author_io(out: &mut std::io::Stdout) -> armature::author::Io<'_> {
    use std::io::IsTerminal as _;
    armature::author::Io {
        live: out.is_terminal() && std::io::stdin().is_terminal(),
        input: armature::author::stdin_lines(),
        out,
    }
}

fn teach(a: armature::teach::TeachArgs) -> Result<u8, Failure> {
    let plan = armature::teach::Plan::new(a).map_err(authored)?;
    let (stop, mut bus) = arm(plan.port(), plan.baud())?;
    let mut stdout = std::io::stdout();
    plan.run(&mut bus, &stop, author_io(&mut stdout))
        .map_err(authored)
}

fn record(a: armature::record::RecordArgs) -> Result<u8, Failure> {
    let plan = armature::record::Plan::new(a).map_err(authored)?;
    let (stop, mut bus) = arm(plan.port(), plan.baud())?;
    let mut stdout = std::io::stdout();
    plan.run(&mut bus, &stop, &SystemClock, author_io(&mut stdout))
        .map_err(authored)
}
