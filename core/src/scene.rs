//! The lab's testing scene: three hierarchy states of one rig, updated together. One always
//! shows the base pose, one shows the key pose picked by hand, and one follows a clip
//! controller. Every update runs interpolate -> concatenate -> convert -> FK on each.
//!
//! The clip-driven state may carry a layer ([`LabScene::layer`]): a second clip blended
//! into its pose, as playback blends it ([`crate::layer`]).
//!
//! The terminal viewer drives exactly this; it is in core so firmware or any other front end
//! can too.

use crate::clip::{ClipController, ClipError, ClipIndex, ClipPool};
use crate::layer::{ClipLayer, LayerError};
use crate::pool::{HierarchicalPosePool, PoseIndex};
use crate::state::{HierarchyState, Interpolation, InterpolationMode, RotationBlend, StateError};
use core::fmt;

/// Which of the scene's states.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SceneState {
    /// Always the base pose.
    Base,
    /// The key pose picked by hand.
    Manual,
    /// Follows the clip controller.
    Animated,
}

impl SceneState {
    /// The three, in display order.
    pub const ALL: [SceneState; 3] = [SceneState::Base, SceneState::Manual, SceneState::Animated];

    /// A short name for the viewer.
    pub const fn name(self) -> &'static str {
        match self {
            SceneState::Base => "base pose",
            SceneState::Manual => "manual key pose",
            SceneState::Animated => "clip controller",
        }
    }

    /// The next state in display order (wrapping).
    pub const fn next(self) -> SceneState {
        match self {
            SceneState::Base => SceneState::Manual,
            SceneState::Manual => SceneState::Animated,
            SceneState::Animated => SceneState::Base,
        }
    }

    /// The previous state in display order (wrapping).
    pub const fn previous(self) -> SceneState {
        match self {
            SceneState::Base => SceneState::Animated,
            SceneState::Manual => SceneState::Base,
            SceneState::Animated => SceneState::Manual,
        }
    }
}

impl fmt::Display for SceneState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why the scene could not be made or updated.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SceneError {
    /// The clip controller refused.
    Clip(ClipError),
    /// A state's update failed.
    State(StateError),
    /// The layer could not be sampled or blended in.
    Layer(LayerError),
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Clip(e) => write!(f, "clip controller: {e}"),
            SceneError::State(e) => write!(f, "hierarchy state: {e}"),
            SceneError::Layer(e) => write!(f, "{e}"),
        }
    }
}

impl core::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            SceneError::Clip(e) => Some(e),
            SceneError::State(e) => Some(e),
            SceneError::Layer(e) => Some(e),
        }
    }
}

impl From<ClipError> for SceneError {
    fn from(e: ClipError) -> Self {
        SceneError::Clip(e)
    }
}

impl From<LayerError> for SceneError {
    fn from(e: LayerError) -> Self {
        SceneError::Layer(e)
    }
}

impl From<StateError> for SceneError {
    fn from(e: StateError) -> Self {
        SceneError::State(e)
    }
}

/// Three hierarchy states of one pose pool, and the controller of the animated one.
#[derive(Clone, Debug)]
pub struct LabScene<'a, const N: usize, const P: usize, const K: usize, const C: usize> {
    pool: &'a HierarchicalPosePool<'a, N, P>,
    /// The state that always shows the base pose.
    pub base: HierarchyState<'a, N>,
    /// The state that shows [`LabScene::manual_key`].
    pub manual: HierarchyState<'a, N>,
    /// The state that follows [`LabScene::controller`] (multi-axis rotations blended as
    /// quaternions, as playback blends them).
    pub animated: HierarchyState<'a, N>,
    /// The clip controller of the animated state.
    pub controller: ClipController<'a, K, C>,
    /// A second clip blended into the animated state, advanced with the controller.
    pub layer: Option<ClipLayer<'a, N, K, C>>,
    manual_key: PoseIndex,
    /// How the animated state samples between keyframes.
    pub mode: InterpolationMode,
}

impl<'a, const N: usize, const P: usize, const K: usize, const C: usize> LabScene<'a, N, P, K, C> {
    /// A scene over `pool` whose controller plays `clip` of `clips`; the manual state starts
    /// on key pose 1 (or the base pose when there is none). Runs one update so every state
    /// is valid at once.
    pub fn new(
        pool: &'a HierarchicalPosePool<'a, N, P>,
        clips: &'a ClipPool<'a, K, C>,
        clip: ClipIndex,
        mode: InterpolationMode,
    ) -> Result<Self, SceneError> {
        let h = pool.hierarchy();
        let mut scene = LabScene {
            pool,
            base: HierarchyState::new(h),
            manual: HierarchyState::new(h),
            animated: HierarchyState::new(h).with_rotation_blend(RotationBlend::Quaternion),
            controller: ClipController::new("controller", clips, clip)?,
            layer: None,
            manual_key: PoseIndex(if pool.pose_count() > 1 { 1 } else { 0 }),
            mode,
        };
        scene.update(0.0)?;
        Ok(scene)
    }

    /// The pose pool.
    pub fn pool(&self) -> &'a HierarchicalPosePool<'a, N, P> {
        self.pool
    }

    /// The key pose the manual state shows.
    pub fn manual_key(&self) -> PoseIndex {
        self.manual_key
    }

    /// Shows the next key pose in the manual state (wrapping through the base pose).
    pub fn next_key(&mut self) {
        let n = self.pool.pose_count() as u16;
        self.manual_key = PoseIndex((self.manual_key.0 + 1) % n);
    }

    /// Shows the previous key pose in the manual state (wrapping).
    pub fn previous_key(&mut self) {
        let n = self.pool.pose_count() as u16;
        self.manual_key = PoseIndex((self.manual_key.0 + n - 1) % n);
    }

    /// One of the three states.
    pub fn state(&self, which: SceneState) -> &HierarchyState<'a, N> {
        match which {
            SceneState::Base => &self.base,
            SceneState::Manual => &self.manual,
            SceneState::Animated => &self.animated,
        }
    }

    /// Advances the controller by `dt_s` seconds and runs the four-phase update on every
    /// state. A non-finite `dt_s` is refused by the controller and nothing changes.
    pub fn update(&mut self, dt_s: f32) -> Result<(), SceneError> {
        self.controller.update(dt_s)?;
        if let Some(layer) = self.layer.as_mut() {
            layer.update(dt_s)?;
        }
        self.base
            .update(self.pool, Interpolation::Step(PoseIndex::BASE))?;
        self.manual
            .update(self.pool, Interpolation::Step(self.manual_key))?;
        let how = self.controller.interpolation(self.mode);
        match self.layer.as_mut() {
            Some(layer) => layer.update_state(self.pool, self.mode, how, &mut self.animated)?,
            None => self.animated.update(self.pool, how)?,
        }
        Ok(())
    }
}
