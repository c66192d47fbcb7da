//! The viewer's state and input handling, apart from any terminal: the lab scene (base,
//! manual and clip-driven hierarchy states), which state and joint are being edited, the
//! camera, and the optional goal stream to the servos. Keys become [`Action`]s, and
//! [`App::tick`] advances time; both are pure, so tests drive them directly.
//!
//! The text the viewer shows (controller members, the selected joint's poses, the key list)
//! is made here too, as plain lines, so it can be checked without drawing.

use super::projection::{Bounds, Camera, ViewDir, TURN_STEP_DEG};
use crate::rig::{Rig, MAX_CLIPS, MAX_JOINTS, MAX_KEYFRAMES, MAX_POSES, MAX_SERVOS};
use crate::stream::Bus;
use armature_core::clip::{ClipController, ClipIndex, PlaybackDirection, TerminusAction};
use armature_core::dynamixel::ServoId;
use armature_core::hierarchy::NodeIndex;
use armature_core::playback::{GoalStage, PlaybackError};
use armature_core::pool::PoseIndex;
use armature_core::pose::{Channels, SpatialPose};
use armature_core::scene::{LabScene, SceneState};
use armature_core::servo::{GoalFlags, ServoMap, Ticks};
use armature_core::state::{HierarchyState, Interpolation, InterpolationMode};
use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

/// The lab scene at the host rig's capacities.
pub type Scene<'r> = LabScene<'r, MAX_JOINTS, MAX_POSES, MAX_KEYFRAMES, MAX_CLIPS>;

/// The clip controller at the host rig's capacities.
pub type Controller<'r> = ClipController<'r, MAX_KEYFRAMES, MAX_CLIPS>;

/// A hierarchy state at the host rig's capacity.
pub type State<'r> = HierarchyState<'r, MAX_JOINTS>;

/// How much one speed key changes the controller's speed.
pub const SPEED_STEP: f32 = 0.25;

/// The controller's speed stays within `-MAX_SPEED..=MAX_SPEED`.
pub const MAX_SPEED: f32 = 4.0;

/// Everything a key can ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Action {
    /// Edit the next hierarchy state.
    NextState,
    /// Edit the previous hierarchy state.
    PreviousState,
    /// Select the next joint.
    NextJoint,
    /// Select the previous joint.
    PreviousJoint,
    /// Show the next key pose in the manual state.
    NextKeyPose,
    /// Show the previous key pose in the manual state.
    PreviousKeyPose,
    /// Play or pause the clip controller.
    PlayPause,
    /// Swap the controller's playback direction.
    Reverse,
    /// Raise the controller's speed by [`SPEED_STEP`].
    SpeedUp,
    /// Lower the controller's speed by [`SPEED_STEP`].
    SpeedDown,
    /// Play the next clip.
    NextClip,
    /// Play the previous clip.
    PreviousClip,
    /// Jump to the clip's first keyframe.
    FirstKeyframe,
    /// Jump to the clip's last keyframe.
    LastKeyframe,
    /// Cycle the forward terminus action (the clip's, then each override).
    CycleForwardTerminus,
    /// Cycle the reverse terminus action.
    CycleReverseTerminus,
    /// Switch the clip state between step and lerp.
    ToggleInterpolation,
    /// Cycle front, side and top views.
    NextView,
    /// Turn the camera left about the vertical.
    YawLeft,
    /// Turn the camera right about the vertical.
    YawRight,
    /// Raise the camera.
    PitchUp,
    /// Lower the camera.
    PitchDown,
    /// Show all states side by side, or the edited one large.
    ToggleLayout,
    /// Start streaming again after a bus error.
    ResumeStreaming,
    /// Leave the viewer.
    Quit,
    /// Leave the viewer as Ctrl-C would a command: exit code 130.
    Interrupt,
}

/// One line of the key list: the keys, and what they do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Binding {
    /// The keys as shown on screen.
    pub keys: &'static str,
    /// What they do.
    pub help: &'static str,
    /// The actions they trigger (for the test that every action has a key).
    pub actions: &'static [Action],
}

/// The key list, as shown on screen; [`action_for`] is the matching decoder.
pub const BINDINGS: &[Binding] = &[
    Binding {
        keys: "Tab / S-Tab",
        help: "edit next / previous state",
        actions: &[Action::NextState, Action::PreviousState],
    },
    Binding {
        keys: "Down Up / j k",
        help: "next / previous joint",
        actions: &[Action::NextJoint, Action::PreviousJoint],
    },
    Binding {
        keys: "Right Left / n p",
        help: "next / previous key pose (manual)",
        actions: &[Action::NextKeyPose, Action::PreviousKeyPose],
    },
    Binding {
        keys: "Space",
        help: "play / pause the controller",
        actions: &[Action::PlayPause],
    },
    Binding {
        keys: "r",
        help: "reverse playback",
        actions: &[Action::Reverse],
    },
    Binding {
        keys: "+ / -",
        help: "speed up / down",
        actions: &[Action::SpeedUp, Action::SpeedDown],
    },
    Binding {
        keys: "] / [",
        help: "next / previous clip",
        actions: &[Action::NextClip, Action::PreviousClip],
    },
    Binding {
        keys: "Home End / g G",
        help: "first / last keyframe",
        actions: &[Action::FirstKeyframe, Action::LastKeyframe],
    },
    Binding {
        keys: "f / b",
        help: "cycle forward / reverse end action",
        actions: &[Action::CycleForwardTerminus, Action::CycleReverseTerminus],
    },
    Binding {
        keys: "i",
        help: "step / lerp interpolation",
        actions: &[Action::ToggleInterpolation],
    },
    Binding {
        keys: "v",
        help: "front / side / top view",
        actions: &[Action::NextView],
    },
    Binding {
        keys: "a d / w s",
        help: "turn the view (yaw / pitch)",
        actions: &[
            Action::YawLeft,
            Action::YawRight,
            Action::PitchUp,
            Action::PitchDown,
        ],
    },
    Binding {
        keys: "z",
        help: "all states / edited state large",
        actions: &[Action::ToggleLayout],
    },
    Binding {
        keys: "o",
        help: "resume streaming after a bus error",
        actions: &[Action::ResumeStreaming],
    },
    Binding {
        keys: "q / Esc",
        help: "quit",
        actions: &[Action::Quit],
    },
    Binding {
        keys: "C-c",
        help: "quit, as interrupted (exit 130)",
        actions: &[Action::Interrupt],
    },
];

/// The action a key press asks for; releases and repeats of other kinds are ignored.
pub fn action_for(key: KeyEvent) -> Option<Action> {
    if key.kind == KeyEventKind::Release {
        return None;
    }
    let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
    let action = match key.code {
        KeyCode::Char('c') if ctrl => Action::Interrupt,
        KeyCode::Tab => Action::NextState,
        KeyCode::BackTab => Action::PreviousState,
        KeyCode::Down | KeyCode::Char('j') => Action::NextJoint,
        KeyCode::Up | KeyCode::Char('k') => Action::PreviousJoint,
        KeyCode::Right | KeyCode::Char('n') => Action::NextKeyPose,
        KeyCode::Left | KeyCode::Char('p') => Action::PreviousKeyPose,
        KeyCode::Char(' ') => Action::PlayPause,
        KeyCode::Char('r') => Action::Reverse,
        KeyCode::Char('+') | KeyCode::Char('=') => Action::SpeedUp,
        KeyCode::Char('-') | KeyCode::Char('_') => Action::SpeedDown,
        KeyCode::Char(']') => Action::NextClip,
        KeyCode::Char('[') => Action::PreviousClip,
        KeyCode::Home | KeyCode::Char('g') => Action::FirstKeyframe,
        KeyCode::End | KeyCode::Char('G') => Action::LastKeyframe,
        KeyCode::Char('f') => Action::CycleForwardTerminus,
        KeyCode::Char('b') => Action::CycleReverseTerminus,
        KeyCode::Char('i') => Action::ToggleInterpolation,
        KeyCode::Char('v') => Action::NextView,
        KeyCode::Char('a') => Action::YawLeft,
        KeyCode::Char('d') => Action::YawRight,
        KeyCode::Char('w') => Action::PitchUp,
        KeyCode::Char('s') => Action::PitchDown,
        KeyCode::Char('z') => Action::ToggleLayout,
        KeyCode::Char('o') => Action::ResumeStreaming,
        KeyCode::Char('q') | KeyCode::Esc => Action::Quit,
        _ => return None,
    };
    Some(action)
}

/// How the state panes are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PaneLayout {
    /// Every state in its own pane, side by side.
    #[default]
    All,
    /// Only the edited state, in one large pane.
    Edited,
}

/// Why the viewer could not start.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// The rig has no clip for the clip-driven state.
    #[error("the rig '{0}' has no clips; the viewer's clip controller state needs at least one")]
    NoClips(String),
    /// The scene refused the rig.
    #[error("cannot set up the scene: {0}")]
    Scene(String),
}

/// Streaming the edited state's joint angles to the servos, through core's goal stage:
/// the joint limits and the rig's step limit apply, and the stage runs exactly once per
/// Sync Write sent, so one frame never moves more than one step.
pub struct Streaming<'r> {
    servos: &'r ServoMap<MAX_SERVOS>,
    stage: GoalStage<MAX_SERVOS>,
    ids: Vec<ServoId>,
    target: String,
    active: bool,
    sent: u64,
    last_error: Option<String>,
}

impl<'r> Streaming<'r> {
    /// A stream for `rig` to the bus described as `target` (shown on screen), starting from
    /// the servos' present positions (rig order), so that the first goal moves at most one
    /// step from where each servo stands.
    pub fn new(
        rig: &'r Rig,
        target: impl Into<String>,
        present: &[Ticks],
    ) -> Result<Streaming<'r>, PlaybackError> {
        let mut stage = GoalStage::new(rig.max_step_ticks);
        stage.start(&rig.servo_map, present)?;
        Ok(Streaming {
            servos: &rig.servo_map,
            stage,
            ids: rig.servo_ids(),
            target: target.into(),
            active: true,
            sent: 0,
            last_error: None,
        })
    }

    /// Where the goals go.
    pub fn target(&self) -> &str {
        &self.target
    }

    /// False once a bus error has stopped streaming.
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// Sync Writes sent so far.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// What the goal shaper did to the last goals sent (limits, step clamping).
    pub fn flags(&self) -> GoalFlags {
        self.stage.flags()
    }

    /// The bus error that stopped streaming, if one did.
    pub fn last_error(&self) -> Option<&str> {
        self.last_error.as_deref()
    }

    /// The last goals sent (the start positions before the first), with their servo IDs,
    /// in rig order.
    pub fn goals(&self) -> impl Iterator<Item = (u8, i32)> + '_ {
        self.stage.items(self.servos).map(|(id, t)| (id.get(), t.0))
    }
}

/// What the selected joint shows as its key pose in the edited state.
#[derive(Clone, Debug, PartialEq)]
pub enum KeyShown {
    /// The state shows the base pose: no key pose on top.
    Identity,
    /// One key pose (the joint's entry in it).
    Key {
        /// The key pose.
        pose: PoseIndex,
        /// Its name.
        name: String,
        /// The joint's delta in that key pose.
        delta: SpatialPose,
    },
    /// A blend of two key poses.
    Blend {
        /// Name of the pose at `u = 0`.
        from: String,
        /// Name of the pose at `u = 1`.
        to: String,
        /// The blend parameter.
        u: f32,
        /// The joint's blended delta (the state's sample pose).
        delta: SpatialPose,
    },
}

/// The selected joint as the edited state has it.
#[derive(Clone, Debug, PartialEq)]
pub struct JointInfo {
    /// The joint.
    pub index: NodeIndex,
    /// Its name.
    pub name: String,
    /// Its parent's name, or `None` for a root.
    pub parent: Option<String>,
    /// The components key poses may animate.
    pub channels: Channels,
    /// The joint's base pose.
    pub base: SpatialPose,
    /// The key pose on top of it.
    pub key: KeyShown,
    /// Where the joint is in object space.
    pub object_position: [f32; 3],
}

/// The viewer: the scene, what is being edited, how it is looked at, and the servos.
pub struct App<'r> {
    rig: &'r Rig,
    scene: Box<Scene<'r>>,
    edited: SceneState,
    joint: NodeIndex,
    camera: Camera,
    view: Option<ViewDir>,
    layout: PaneLayout,
    // Where Space resumes after a pause: the controller forgets its direction when paused.
    resume: PlaybackDirection,
    // Object-space positions of every joint in every key pose: the figure is fitted to
    // their bounds, so it neither jumps nor zooms as poses change.
    pose_points: Vec<[f32; 3]>,
    bounds: Bounds,
    streaming: Option<Streaming<'r>>,
    status: String,
    quit: Option<super::ViewEnd>,
    frames: u64,
    time_s: f64,
}

impl<'r> App<'r> {
    /// A viewer of `rig`, seen from `view`: the manual state on key pose 1, the controller
    /// playing the rig's first clip forward, in step mode.
    pub fn new(rig: &'r Rig, view: ViewDir) -> Result<App<'r>, AppError> {
        if rig.clips.count() == 0 {
            return Err(AppError::NoClips(rig.name.clone()));
        }
        let scene = LabScene::new(&rig.pool, &rig.clips, ClipIndex(0), InterpolationMode::Step)
            .map_err(|e| AppError::Scene(e.to_string()))?;
        let pose_points = all_pose_points(rig);
        let camera = view.camera();
        let mut app = App {
            rig,
            scene: Box::new(scene),
            edited: SceneState::Manual,
            joint: NodeIndex(0),
            camera,
            view: Some(view),
            layout: PaneLayout::All,
            resume: PlaybackDirection::Forward,
            bounds: Bounds::EMPTY,
            pose_points,
            streaming: None,
            status: String::from("ready"),
            quit: None,
            frames: 0,
            time_s: 0.0,
        };
        app.refit();
        Ok(app)
    }

    /// Streams the edited state's goals from now on (see [`App::stream`]).
    pub fn with_streaming(mut self, streaming: Streaming<'r>) -> App<'r> {
        self.streaming = Some(streaming);
        self
    }

    /// The rig.
    pub fn rig(&self) -> &'r Rig {
        self.rig
    }

    /// The scene.
    pub fn scene(&self) -> &Scene<'r> {
        &self.scene
    }

    /// The clip controller.
    pub fn controller(&self) -> &Controller<'r> {
        &self.scene.controller
    }

    /// The state being edited (and streamed).
    pub fn edited(&self) -> SceneState {
        self.edited
    }

    /// The selected joint.
    pub fn joint(&self) -> NodeIndex {
        self.joint
    }

    /// The camera.
    pub fn camera(&self) -> Camera {
        self.camera
    }

    /// The named view, or `None` once the camera has been turned away from it.
    pub fn view(&self) -> Option<ViewDir> {
        self.view
    }

    /// How the panes are laid out.
    pub fn layout(&self) -> PaneLayout {
        self.layout
    }

    /// The box (as the camera sees it) that every pose of the rig fits in.
    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// The stream to the servos, if there is one.
    pub fn streaming(&self) -> Option<&Streaming<'r>> {
        self.streaming.as_ref()
    }

    /// What the last action did, or the last error.
    pub fn status(&self) -> &str {
        &self.status
    }

    /// True once quit was asked for.
    pub fn should_quit(&self) -> bool {
        self.quit.is_some()
    }

    /// How the user asked to end the viewer, once they have.
    pub fn end(&self) -> Option<super::ViewEnd> {
        self.quit
    }

    /// Frames ticked so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Seconds of wall time ticked so far.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The states shown, in display order.
    pub fn states(&self) -> &'static [SceneState] {
        &SceneState::ALL
    }

    /// One hierarchy state of the scene.
    pub fn state(&self, which: SceneState) -> &State<'r> {
        self.scene.state(which)
    }

    /// The name of pose `pose` ("base" for pose 0).
    pub fn pose_name(&self, pose: PoseIndex) -> &str {
        self.rig
            .pose_names
            .get(pose.get())
            .map_or("?", String::as_str)
    }

    /// The name of joint `joint`.
    pub fn joint_name(&self, joint: NodeIndex) -> &str {
        self.rig
            .hierarchy
            .node(joint)
            .map_or("?", |n| n.name.as_str())
    }

    /// Applies a key press; returns whether the key meant anything.
    pub fn handle_key(&mut self, key: KeyEvent) -> bool {
        match action_for(key) {
            Some(action) => {
                self.apply(action);
                true
            }
            None => false,
        }
    }

    /// Carries out one action.
    pub fn apply(&mut self, action: Action) {
        let joints = self.rig.hierarchy.count().max(1) as u16;
        match action {
            Action::NextState => {
                self.edited = self.edited.next();
                self.status = format!("editing the {} state", self.edited);
            }
            Action::PreviousState => {
                self.edited = self.edited.previous();
                self.status = format!("editing the {} state", self.edited);
            }
            Action::NextJoint => self.joint = NodeIndex((self.joint.0 + 1) % joints),
            Action::PreviousJoint => self.joint = NodeIndex((self.joint.0 + joints - 1) % joints),
            Action::NextKeyPose | Action::PreviousKeyPose => {
                if action == Action::NextKeyPose {
                    self.scene.next_key();
                } else {
                    self.scene.previous_key();
                }
                let key = self.scene.manual_key();
                self.status = format!("manual state: key pose {} \"{}\"", key, self.pose_name(key));
                // The key pose shows at once, not a frame later.
                self.refresh();
            }
            Action::PlayPause => {
                let c = &mut self.scene.controller;
                if c.direction() == PlaybackDirection::Paused {
                    c.set_direction(self.resume);
                    self.status = format!("playing {}", self.resume);
                } else {
                    self.resume = c.direction();
                    c.pause();
                    self.status = String::from("paused");
                }
            }
            Action::Reverse => {
                self.scene.controller.reverse();
                self.resume = self.resume.flipped();
                self.status = format!("direction {}", self.scene.controller.direction());
            }
            Action::SpeedUp | Action::SpeedDown => {
                let step = if action == Action::SpeedUp {
                    SPEED_STEP
                } else {
                    -SPEED_STEP
                };
                let c = &mut self.scene.controller;
                let speed = (c.speed() + step).clamp(-MAX_SPEED, MAX_SPEED);
                // The speed is always finite here, so this cannot be refused.
                let _ = c.set_speed(speed);
                self.status = format!("speed {:.2}", c.speed());
            }
            Action::NextClip | Action::PreviousClip => {
                let count = self.rig.clips.count().max(1) as u16;
                let now = self.scene.controller.clip_index().0;
                let next = if action == Action::NextClip {
                    (now + 1) % count
                } else {
                    (now + count - 1) % count
                };
                match self.scene.controller.set_clip(ClipIndex(next)) {
                    Ok(()) => {
                        self.status = format!(
                            "clip {} \"{}\"",
                            next,
                            self.scene.controller.clip().name().as_str()
                        )
                    }
                    Err(e) => self.status = format!("cannot change clip: {e}"),
                }
                self.refresh();
            }
            Action::FirstKeyframe => {
                self.scene.controller.jump_to_first_keyframe();
                self.status = String::from("first keyframe");
                self.refresh();
            }
            Action::LastKeyframe => {
                self.scene.controller.jump_to_last_keyframe();
                self.status = String::from("last keyframe");
                self.refresh();
            }
            Action::CycleForwardTerminus | Action::CycleReverseTerminus => {
                self.cycle_terminus(action == Action::CycleForwardTerminus)
            }
            Action::ToggleInterpolation => {
                self.scene.mode = match self.scene.mode {
                    InterpolationMode::Step => InterpolationMode::Lerp,
                    InterpolationMode::Lerp => InterpolationMode::Step,
                };
                self.status = format!("clip state interpolation: {}", self.scene.mode);
                self.refresh();
            }
            Action::NextView => {
                let next = self.view.map_or(ViewDir::Front, ViewDir::next);
                self.set_view(next);
            }
            Action::YawLeft => self.turn(-TURN_STEP_DEG, 0.0),
            Action::YawRight => self.turn(TURN_STEP_DEG, 0.0),
            Action::PitchUp => self.turn(0.0, TURN_STEP_DEG),
            Action::PitchDown => self.turn(0.0, -TURN_STEP_DEG),
            Action::ToggleLayout => {
                self.layout = match self.layout {
                    PaneLayout::All => PaneLayout::Edited,
                    PaneLayout::Edited => PaneLayout::All,
                }
            }
            Action::ResumeStreaming => match self.streaming.as_mut() {
                Some(s) => {
                    s.active = true;
                    self.status = String::from("streaming resumed");
                }
                None => self.status = String::from("no bus: nothing to stream to"),
            },
            Action::Quit => self.quit = Some(super::ViewEnd::Quit),
            Action::Interrupt => {
                self.quit = Some(super::ViewEnd::Signal(crate::signals::Signal::Interrupt))
            }
        }
    }

    /// Switches to a named view.
    pub fn set_view(&mut self, view: ViewDir) {
        self.view = Some(view);
        self.camera = view.camera();
        self.status = format!("{view} view");
        self.refit();
    }

    fn turn(&mut self, yaw_deg: f64, pitch_deg: f64) {
        self.camera = self.camera.turned(yaw_deg, pitch_deg);
        self.view = ViewDir::ALL.into_iter().find(|v| v.camera() == self.camera);
        self.status = format!(
            "view yaw {:.0}, pitch {:.0}",
            self.camera.yaw_deg, self.camera.pitch_deg
        );
        self.refit();
    }

    fn refit(&mut self) {
        self.bounds = Bounds::of_points(&self.camera, &self.pose_points);
    }

    /// The terminus actions a cycle goes through: the clip's own, then each override.
    fn terminus_choices(&self) -> Vec<Option<TerminusAction>> {
        let mut choices = vec![
            None,
            Some(TerminusAction::Loop),
            Some(TerminusAction::Stop),
            Some(TerminusAction::PingPong),
        ];
        choices.extend(
            (0..self.rig.clips.count()).map(|c| Some(TerminusAction::Play(ClipIndex(c as u16)))),
        );
        choices
    }

    fn cycle_terminus(&mut self, forward: bool) {
        let choices = self.terminus_choices();
        let (fwd, rev) = self.scene.controller.terminus_override();
        let now = if forward { fwd } else { rev };
        let at = choices.iter().position(|c| *c == now).unwrap_or(0);
        let next = choices.get((at + 1) % choices.len()).copied().flatten();
        let (f, r) = if forward { (next, rev) } else { (fwd, next) };
        let end = if forward { "forward" } else { "reverse" };
        match self.scene.controller.set_terminus_override(f, r) {
            Ok(()) => {
                self.status = match next {
                    None => format!("{end} end: the clip's own"),
                    Some(a) => format!("{end} end: {}", self.terminus_text(a)),
                }
            }
            Err(e) => self.status = format!("cannot set the {end} end: {e}"),
        }
    }

    /// A terminus action in words, with the target clip's name for a play.
    pub fn terminus_text(&self, action: TerminusAction) -> String {
        match action {
            TerminusAction::Play(c) => format!(
                "play clip {} \"{}\"",
                c,
                self.rig.clips.clip(c).map_or("?", |c| c.name().as_str())
            ),
            other => other.to_string(),
        }
    }

    /// Advances the viewer by `dt_s` seconds: updates the controller and runs the four-phase
    /// update on every state. A negative or non-finite step counts as no time.
    pub fn tick(&mut self, dt_s: f64) {
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s
        } else {
            0.0
        };
        self.frames += 1;
        self.time_s += dt_s;
        if let Err(e) = self.scene.update(dt_s as f32) {
            self.status = format!("update failed: {e}");
        }
    }

    /// Re-runs the four-phase update without advancing time (after an edit).
    fn refresh(&mut self) {
        if let Err(e) = self.scene.update(0.0) {
            self.status = format!("update failed: {e}");
        }
    }

    /// Makes the edited state's goals (one run of the goal stage) and sends them as one Sync
    /// Write, while streaming is active. A bus error stops streaming (the viewer goes on)
    /// and is kept for the screen.
    pub fn stream(&mut self, bus: &mut Bus<'_>) {
        let Some(s) = self.streaming.as_mut() else {
            return;
        };
        if !s.active || s.ids.is_empty() {
            return;
        }
        let state = self.scene.state(self.edited);
        if let Err(e) = s.stage.shape(s.servos, state.local().spatial_poses) {
            s.active = false;
            s.last_error = Some(e.to_string());
            self.status = String::from("streaming stopped");
            return;
        }
        match bus.write_goals(&s.ids, s.stage.goals()) {
            Ok(()) => {
                s.sent += 1;
                s.last_error = None;
            }
            Err(e) => {
                s.active = false;
                s.last_error = Some(crate::error_text(&e));
                self.status = String::from("bus error: streaming stopped (o resumes)");
            }
        }
    }

    /// Object-space positions of every joint of a state (NaN-free: a non-finite position
    /// is reported as `None`).
    pub fn positions(&self, which: SceneState) -> Vec<Option<[f32; 3]>> {
        positions_of(self.rig, self.scene.state(which))
    }

    /// The selected joint as the edited state shows it.
    pub fn joint_info(&self) -> JointInfo {
        let rig = self.rig;
        let joint = self.joint;
        let node = rig.hierarchy.node(joint);
        let parent = node
            .and_then(|n| n.parent)
            .map(|p| self.joint_name(p).to_string());
        let base = rig
            .pool
            .spatial_pose(PoseIndex::BASE, joint)
            .copied()
            .unwrap_or(SpatialPose::IDENTITY);
        let state = self.scene.state(self.edited);
        let key_of = |pose: PoseIndex| {
            if pose == PoseIndex::BASE {
                KeyShown::Identity
            } else {
                KeyShown::Key {
                    pose,
                    name: self.pose_name(pose).to_string(),
                    delta: rig
                        .pool
                        .spatial_pose(pose, joint)
                        .copied()
                        .unwrap_or(SpatialPose::IDENTITY),
                }
            }
        };
        let key = match self.edited {
            SceneState::Base => KeyShown::Identity,
            SceneState::Manual => key_of(self.scene.manual_key()),
            SceneState::Animated => match self.scene.controller.interpolation(self.scene.mode) {
                Interpolation::Step(p) => key_of(p),
                Interpolation::Lerp { from, to, u } => KeyShown::Blend {
                    from: self.pose_name(from).to_string(),
                    to: self.pose_name(to).to_string(),
                    u,
                    delta: state
                        .sample()
                        .get(joint)
                        .copied()
                        .unwrap_or(SpatialPose::IDENTITY),
                },
            },
        };
        JointInfo {
            index: joint,
            name: self.joint_name(joint).to_string(),
            parent,
            channels: rig.pool.channels(joint),
            base,
            key,
            object_position: state.object_position(joint).unwrap_or([0.0; 3]),
        }
    }

    /// What one state shows, in a few words (for its pane's title).
    pub fn state_caption(&self, which: SceneState) -> String {
        match which {
            SceneState::Base => String::from("base pose"),
            SceneState::Manual => {
                let k = self.scene.manual_key();
                format!("key pose {} {}", k, self.pose_name(k))
            }
            SceneState::Animated => {
                let c = &self.scene.controller;
                format!(
                    "keyframe {} {} ({})",
                    c.keyframe_index(),
                    self.pose_name(c.keyframe().pose()),
                    self.scene.mode
                )
            }
        }
    }

    /// Every member of the clip controller, one per line.
    pub fn controller_lines(&self) -> Vec<String> {
        let c = &self.scene.controller;
        let clip = c.clip();
        let kf = c.keyframe();
        let (fwd, rev) = c.terminus_override();
        let marked = |o: Option<TerminusAction>| {
            if o.is_some() {
                " (override)"
            } else {
                " (clip's)"
            }
        };
        vec![
            format!(
                "controller \"{}\" -> state \"{}\"",
                c.name().as_str(),
                SceneState::Animated
            ),
            format!(
                "  clip {} \"{}\": keyframes {}..={}, {:.3} s",
                c.clip_index(),
                clip.name().as_str(),
                clip.first(),
                clip.last(),
                clip.duration_s()
            ),
            format!(
                "  keyframe {} (pose {} \"{}\"): {:.3} of {:.3} s, u {:.3}",
                c.keyframe_index(),
                kf.pose(),
                self.pose_name(kf.pose()),
                c.keyframe_time_s(),
                kf.duration_s(),
                c.keyframe_param()
            ),
            format!(
                "  clip time {:.3} of {:.3} s, u {:.3}",
                c.clip_time_s(),
                clip.duration_s(),
                c.clip_param()
            ),
            format!(
                "  direction {}, speed {:.2}, {} (next pose \"{}\")",
                c.direction(),
                c.speed(),
                self.scene.mode,
                self.pose_name(c.next_pose())
            ),
            format!(
                "  forward end: {}{}",
                self.terminus_text(c.forward_terminus()),
                marked(fwd)
            ),
            format!(
                "  reverse end: {}{}",
                self.terminus_text(c.reverse_terminus()),
                marked(rev)
            ),
        ]
    }

    /// The selected joint's poses, as lines.
    pub fn joint_lines(&self) -> Vec<String> {
        let info = self.joint_info();
        let count = self.rig.hierarchy.count();
        let mut lines = vec![
            format!(
                "edited state: {} ({})",
                self.edited,
                self.state_caption(self.edited)
            ),
            format!(
                "joint {}/{} \"{}\", parent {}, channels {}",
                info.index.get() + 1,
                count,
                info.name,
                info.parent.as_deref().unwrap_or("none (root)"),
                info.channels
            ),
            format!("  base pose: {}", pose_text(&info.base)),
        ];
        lines.push(match &info.key {
            KeyShown::Identity => String::from("  key pose:  identity"),
            KeyShown::Key { pose, name, delta } => {
                format!("  key pose:  {} \"{}\": {}", pose, name, pose_text(delta))
            }
            KeyShown::Blend { from, to, u, delta } => format!(
                "  key pose:  \"{}\" -> \"{}\" at u {:.3}: {}",
                from,
                to,
                u,
                pose_text(delta)
            ),
        });
        let p = info.object_position;
        lines.push(format!(
            "  object position: ({:.3}, {:.3}, {:.3})",
            p[0], p[1], p[2]
        ));
        lines
    }

    /// The servo stream's state, as lines (empty without a bus).
    pub fn stream_lines(&self, max_goals: usize) -> Vec<String> {
        let Some(s) = self.streaming.as_ref() else {
            return vec![String::from(
                "servos: no bus (view only; a port or the virtual bus streams the edited state)",
            )];
        };
        let mut lines = vec![format!(
            "servos: {} the {} state to {} ({} Sync Writes){}{}",
            if s.active { "streaming" } else { "stopped;" },
            self.edited,
            s.target,
            s.sent,
            if s.flags().limited { ", limited" } else { "" },
            if s.flags().slewed {
                ", step-clamped"
            } else {
                ""
            },
        )];
        let goals: Vec<String> = s
            .goals()
            .take(max_goals)
            .map(|(id, t)| format!("{id}:{t}"))
            .collect();
        let more = s.ids.len().saturating_sub(max_goals);
        let mut text = format!("  goals {}", goals.join(" "));
        if more > 0 {
            text.push_str(&format!(" (+{more} more)"));
        }
        lines.push(text);
        if let Some(e) = &s.last_error {
            lines.push(format!("  bus error: {e}"));
        }
        lines
    }
}

/// A spatial pose in words: rotation (degrees), scale and translation.
pub fn pose_text(p: &SpatialPose) -> String {
    let r = p.rotation_deg;
    let s = p.scale;
    let t = p.translation;
    format!(
        "rot ({:.1}, {:.1}, {:.1}) deg, scale ({:.2}, {:.2}, {:.2}), move ({:.3}, {:.3}, {:.3})",
        r[0], r[1], r[2], s[0], s[1], s[2], t[0], t[1], t[2]
    )
}

/// Object-space positions of every joint of `state`; non-finite ones are `None`.
pub fn positions_of(rig: &Rig, state: &State<'_>) -> Vec<Option<[f32; 3]>> {
    (0..rig.hierarchy.count())
        .map(|n| {
            state
                .object_position(NodeIndex(n as u16))
                .filter(|p| p.iter().all(|c| c.is_finite()))
        })
        .collect()
}

/// Every joint position of every pose in the rig's pool (the base pose and each key pose).
fn all_pose_points(rig: &Rig) -> Vec<[f32; 3]> {
    let mut state = HierarchyState::new(rig.hierarchy);
    let mut points = Vec::new();
    for p in 0..rig.pool.pose_count() {
        if state
            .update(&rig.pool, Interpolation::Step(PoseIndex(p as u16)))
            .is_ok()
        {
            points.extend(positions_of(rig, &state).into_iter().flatten());
        }
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn rig(name: &str) -> Rig {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../rigs")
            .join(name);
        Rig::load(&path).expect("shipped rig loads")
    }

    fn key(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    #[test]
    fn every_action_has_a_listed_key_that_decodes_to_it() {
        let listed: Vec<Action> = BINDINGS
            .iter()
            .flat_map(|b| b.actions.iter().copied())
            .collect();
        let codes = [
            KeyCode::Tab,
            KeyCode::BackTab,
            KeyCode::Down,
            KeyCode::Up,
            KeyCode::Right,
            KeyCode::Left,
            KeyCode::Home,
            KeyCode::End,
            KeyCode::Esc,
        ];
        let mut decoded: Vec<Action> = codes.iter().filter_map(|c| action_for(key(*c))).collect();
        for ch in " rf+-][gGbivadwszoqjknp".chars() {
            decoded.extend(action_for(key(KeyCode::Char(ch))));
        }
        decoded.extend(action_for(KeyEvent::new(
            KeyCode::Char('c'),
            KeyModifiers::CONTROL,
        )));
        for a in &listed {
            assert!(decoded.contains(a), "{a:?} has no key");
        }
        for a in &decoded {
            assert!(listed.contains(a), "{a:?} is not in the key list");
        }
        assert_eq!(
            action_for(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL)),
            Some(Action::Interrupt)
        );
        let mut release = key(KeyCode::Char('q'));
        release.kind = KeyEventKind::Release;
        assert_eq!(action_for(release), None);
        assert_eq!(action_for(key(KeyCode::Char('x'))), None);
    }

    #[test]
    fn states_joints_and_key_poses_wrap() {
        let rig = rig("humanoid.toml");
        let mut app = App::new(&rig, ViewDir::Front).unwrap();
        assert_eq!(app.edited(), SceneState::Manual);
        app.apply(Action::NextState);
        assert_eq!(app.edited(), SceneState::Animated);
        app.apply(Action::NextState);
        assert_eq!(app.edited(), SceneState::Base);
        app.apply(Action::PreviousState);
        assert_eq!(app.edited(), SceneState::Animated);

        app.apply(Action::PreviousJoint);
        assert_eq!(app.joint().get(), rig.hierarchy.count() - 1);
        app.apply(Action::NextJoint);
        assert_eq!(app.joint().get(), 0);

        assert_eq!(app.scene().manual_key(), PoseIndex(1));
        let poses = rig.pool.pose_count() as u16;
        for i in 0..poses {
            app.apply(Action::NextKeyPose);
            assert_eq!(app.scene().manual_key(), PoseIndex((2 + i) % poses));
        }
        app.apply(Action::PreviousKeyPose);
        assert_eq!(app.scene().manual_key(), PoseIndex(0));
    }

    #[test]
    fn the_key_pose_shown_is_identity_on_the_base_pose() {
        let rig = rig("humanoid.toml");
        let mut app = App::new(&rig, ViewDir::Front).unwrap();
        let shoulder = rig.hierarchy.index_of("shoulder_r").unwrap();
        while app.joint() != shoulder {
            app.apply(Action::NextJoint);
        }
        let info = app.joint_info();
        assert_eq!(info.name, "shoulder_r");
        assert_eq!(info.base.rotation_deg, [0.0, 30.0, -10.0]);
        match &info.key {
            KeyShown::Key { name, delta, .. } => {
                assert_eq!(name, "arms_raised");
                assert_eq!(delta.rotation_deg, [0.0, -60.0, 0.0]);
            }
            other => panic!("expected a key pose, got {other:?}"),
        }
        app.apply(Action::PreviousKeyPose);
        assert_eq!(app.joint_info().key, KeyShown::Identity);
        assert!(app.joint_lines().iter().any(|l| l.contains("identity")));
        app.apply(Action::PreviousState);
        assert_eq!(app.edited(), SceneState::Base);
        assert_eq!(app.joint_info().key, KeyShown::Identity);
    }

    #[test]
    fn controller_keys_reach_the_controller() {
        let rig = rig("openmanipulator-x.toml");
        let mut app = App::new(&rig, ViewDir::Front).unwrap();
        assert_eq!(app.controller().direction(), PlaybackDirection::Forward);
        app.apply(Action::PlayPause);
        assert_eq!(app.controller().direction(), PlaybackDirection::Paused);
        app.tick(0.5);
        assert_eq!(app.controller().clip_time_s(), 0.0);
        app.apply(Action::Reverse);
        app.apply(Action::PlayPause);
        assert_eq!(app.controller().direction(), PlaybackDirection::Reverse);
        app.apply(Action::Reverse);
        assert_eq!(app.controller().direction(), PlaybackDirection::Forward);

        for _ in 0..100 {
            app.apply(Action::SpeedUp);
        }
        assert_eq!(app.controller().speed(), MAX_SPEED);
        for _ in 0..100 {
            app.apply(Action::SpeedDown);
        }
        assert_eq!(app.controller().speed(), -MAX_SPEED);

        app.apply(Action::NextClip);
        assert_eq!(app.controller().clip_index(), ClipIndex(1));
        app.apply(Action::PreviousClip);
        app.apply(Action::PreviousClip);
        assert_eq!(app.controller().clip_index().get(), rig.clips.count() - 1);

        app.apply(Action::NextClip);
        app.apply(Action::LastKeyframe);
        assert_eq!(
            app.controller().keyframe_index(),
            app.controller().clip().last()
        );
        app.apply(Action::FirstKeyframe);
        assert_eq!(
            app.controller().keyframe_index(),
            app.controller().clip().first()
        );

        app.apply(Action::ToggleInterpolation);
        assert_eq!(app.scene().mode, InterpolationMode::Lerp);
        app.apply(Action::ToggleInterpolation);
        assert_eq!(app.scene().mode, InterpolationMode::Step);
    }

    #[test]
    fn terminus_cycles_through_every_action_and_back() {
        let rig = rig("openmanipulator-x.toml");
        let mut app = App::new(&rig, ViewDir::Front).unwrap();
        let n = 4 + rig.clips.count();
        let mut seen = Vec::new();
        for _ in 0..n {
            app.apply(Action::CycleForwardTerminus);
            seen.push(app.controller().terminus_override().0);
        }
        assert_eq!(seen.last(), Some(&None));
        assert_eq!(seen[0], Some(TerminusAction::Loop));
        assert_eq!(seen[1], Some(TerminusAction::Stop));
        assert_eq!(seen[2], Some(TerminusAction::PingPong));
        assert_eq!(seen[3], Some(TerminusAction::Play(ClipIndex(0))));
        app.apply(Action::CycleReverseTerminus);
        assert_eq!(
            app.controller().terminus_override(),
            (None, Some(TerminusAction::Loop))
        );
        assert!(app
            .controller_lines()
            .iter()
            .any(|l| l.contains("reverse end: loop (override)")));
    }

    #[test]
    fn ticks_advance_the_keyframe_and_bad_steps_do_nothing() {
        let rig = rig("humanoid.toml");
        let mut app = App::new(&rig, ViewDir::Front).unwrap();
        let first = app.controller().keyframe_index();
        for _ in 0..40 {
            app.tick(1.0 / 30.0);
        }
        assert_ne!(app.controller().keyframe_index(), first);
        let t = app.controller().clip_time_s();
        app.tick(f64::NAN);
        app.tick(-1.0);
        app.tick(f64::INFINITY);
        assert_eq!(app.controller().clip_time_s(), t);
    }

    #[test]
    fn views_turn_and_refit() {
        let rig = rig("humanoid.toml");
        let mut app = App::new(&rig, ViewDir::Front).unwrap();
        let (w_front, h_front) = app.bounds().size();
        app.apply(Action::NextView);
        assert_eq!(app.view(), Some(ViewDir::Side));
        let (w_side, h_side) = app.bounds().size();
        // From the side the arms, spread along x, are seen end on.
        assert!(w_side < w_front && (h_side - h_front).abs() < 1e-3);
        app.apply(Action::NextView);
        assert_eq!(app.view(), Some(ViewDir::Top));
        let (w_top, h_top) = app.bounds().size();
        // From above, the standing figure's height is gone.
        assert!(h_top < 0.6 * h_front && (w_top - w_front).abs() < 1e-3);
        app.apply(Action::NextView);
        app.apply(Action::YawRight);
        assert_eq!(app.view(), None);
        assert_eq!(app.camera().yaw_deg, TURN_STEP_DEG);
        app.apply(Action::YawLeft);
        assert_eq!(app.view(), Some(ViewDir::Front));
        for _ in 0..6 {
            app.apply(Action::PitchUp);
        }
        assert_eq!(app.view(), Some(ViewDir::Top));
        app.apply(Action::PitchDown);
        assert_eq!(app.camera().pitch_deg, 90.0 - TURN_STEP_DEG);
    }

    /// A bus of the rig's servos, in memory, each at `at`.
    fn mock_bus(rig: &Rig, at: Ticks) -> crate::mock_bus::MockBus {
        crate::mock_bus::MockBus::new(
            rig.servos()
                .map(|s| crate::mock_bus::MockServo::new(s.id(), s.model.number, at))
                .collect(),
        )
    }

    #[test]
    fn goals_follow_the_edited_state_within_the_step_limit() {
        let rig = rig("openmanipulator-x.toml");
        let mut app = App::new(&rig, ViewDir::Front).unwrap();
        app.apply(Action::PreviousKeyPose);
        let start = vec![Ticks::CENTER; rig.servo_map.len()];
        let mut app = app.with_streaming(Streaming::new(&rig, "test", &start).unwrap());
        let base: Vec<(u8, i32)> = app.streaming().unwrap().goals().collect();
        assert_eq!(base.len(), rig.servo_map.len());
        assert!(base.iter().all(|(_, t)| *t == 2048), "{base:?}");
        assert!(app
            .stream_lines(2)
            .iter()
            .any(|l| l.contains("goals 11:2048 12:2048 (+3 more)")));
        let mut bus = mock_bus(&rig, Ticks::CENTER);
        app.apply(Action::NextKeyPose);
        // Key presses do not move the goals; the frame sent does, by one step at most.
        assert_eq!(app.streaming().unwrap().goals().collect::<Vec<_>>(), base);
        app.stream(&mut bus);
        let reach: Vec<(u8, i32)> = app.streaming().unwrap().goals().collect();
        assert_ne!(reach, base);
        let step = rig.max_step_ticks.unwrap() as i32;
        assert!(reach
            .iter()
            .zip(&base)
            .all(|(a, b)| (a.1 - b.1).abs() <= step));
        assert!(app.streaming().unwrap().flags().slewed);
        assert_eq!(bus.goal_frames().len(), 1);
        app.apply(Action::ResumeStreaming);
        assert_eq!(app.status(), "streaming resumed");
    }

    #[test]
    fn many_keys_and_ticks_between_two_frames_still_move_one_step() {
        let rig = rig("openmanipulator-x.toml");
        let start = vec![Ticks::CENTER; rig.servo_map.len()];
        let mut app = App::new(&rig, ViewDir::Front)
            .unwrap()
            .with_streaming(Streaming::new(&rig, "test", &start).unwrap());
        app.apply(Action::PreviousKeyPose);
        let mut bus = mock_bus(&rig, Ticks::CENTER);
        let step = rig.max_step_ticks.unwrap();
        for _ in 0..20 {
            for _ in 0..7 {
                app.apply(Action::NextKeyPose);
                app.tick(1.0 / 30.0);
            }
            app.stream(&mut bus);
        }
        let frames = bus.goal_frames();
        assert_eq!(frames.len(), 20);
        let mut previous: Vec<Ticks> = start.clone();
        for frame in &frames {
            for ((_, goal), prev) in frame.iter().zip(&previous) {
                assert!(goal.distance(*prev) <= step, "{prev} -> {goal}");
            }
            previous = frame.iter().map(|(_, t)| *t).collect();
        }
        assert!(frames
            .iter()
            .any(|f| f.iter().any(|(_, t)| *t != Ticks::CENTER)));
    }

    #[test]
    fn a_rig_without_clips_is_refused_and_a_tiny_one_runs() {
        let one_joint = "name = \"dot\"\n[[joints]]\nname = \"only\"\n";
        let rig = Rig::from_toml(one_joint, Path::new("dot.toml")).unwrap();
        assert!(matches!(
            App::new(&rig, ViewDir::Front),
            Err(AppError::NoClips(_))
        ));
        let with_clip = format!(
            "{one_joint}[[clips]]\nname = \"still\"\nkeyframes = [{{ pose = \"base\", duration = 0.5 }}]\n"
        );
        let rig = Rig::from_toml(&with_clip, Path::new("dot.toml")).unwrap();
        let mut app = App::new(&rig, ViewDir::Front).unwrap();
        for action in [
            Action::NextKeyPose,
            Action::PreviousKeyPose,
            Action::NextJoint,
            Action::PreviousJoint,
            Action::NextClip,
            Action::PreviousClip,
            Action::CycleForwardTerminus,
            Action::CycleReverseTerminus,
            Action::LastKeyframe,
            Action::YawRight,
            Action::PitchDown,
        ] {
            app.apply(action);
            app.tick(0.3);
        }
        assert_eq!(app.scene().manual_key(), PoseIndex(0));
        assert_eq!(app.joint_info().key, KeyShown::Identity);
        assert_eq!(app.positions(SceneState::Manual), vec![Some([0.0; 3])]);
        assert!(!app.bounds().is_empty());
    }

    #[test]
    fn quit_keys_quit() {
        let rig = rig("humanoid.toml");
        for code in [KeyCode::Char('q'), KeyCode::Esc] {
            let mut app = App::new(&rig, ViewDir::Front).unwrap();
            assert!(app.handle_key(key(code)));
            assert!(app.should_quit());
        }
        let mut app = App::new(&rig, ViewDir::Front).unwrap();
        assert!(!app.handle_key(key(KeyCode::F(5))));
        assert!(!app.should_quit());
    }
}
