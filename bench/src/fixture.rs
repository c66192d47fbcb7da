//! armature-core's side of the benchmarks: a built-in rig's pool, one interpolation and the
//! hierarchy state it updates, with one method per measured phase.
//!
//! Every method hides its inputs and outputs behind `black_box`, so that neither criterion's
//! loop nor the probe's can hoist the (idempotent) work out of the loop or drop it.

use crate::floor::{Floor, Product};
use armature_core::math::Mat4;
use armature_core::pool::{HierarchicalPosePool, PoseIndex};
use armature_core::rigs::{humanoid as hum, openmanipulator_x as omx};
use armature_core::state::{HierarchyState, Interpolation};
use core::hint::black_box;

/// How the sample pose is made: a key pose copied, or two blended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `Interpolation::Step` to one key pose.
    Step,
    /// `Interpolation::Lerp` between two key poses, at a `u` that is neither end (so no
    /// angle comes out zero by accident and gets its rotation skipped).
    Lerp,
}

impl Mode {
    /// Both modes, in table order.
    pub const ALL: [Mode; 2] = [Mode::Step, Mode::Lerp];

    /// "step" or "lerp", as the bench ids spell it.
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Step => "step",
            Mode::Lerp => "lerp",
        }
    }

    /// Parses [`Mode::name`].
    pub fn from_name(name: &str) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// The blend parameter of [`Mode::Lerp`].
pub const LERP_U: f32 = 0.37;

/// How many frames [`Fixture::update_moving`] cycles through.
pub const MOVING_FRAMES: u32 = 64;

/// One rig, one interpolation, and the state they update.
#[derive(Clone, Debug)]
pub struct Fixture<const N: usize, const P: usize> {
    pool: &'static HierarchicalPosePool<'static, N, P>,
    how: Interpolation,
    state: HierarchyState<'static, N>,
    /// The key pose [`Fixture::update_moving`] alternates with in step.
    other: PoseIndex,
    /// The frame [`Fixture::update_moving`] showed last.
    frame: u32,
}

/// The OpenManipulator-X (5 joints). Step shows "reach_forward" (it moves four joints);
/// lerp blends "reach_forward" into "look_left" (together they move all five).
pub fn arm(mode: Mode) -> Fixture<{ omx::NODE_COUNT }, { omx::POSE_COUNT }> {
    Fixture::new(&omx::POOL, mode, PoseIndex(1), PoseIndex(2))
}

/// The reference humanoid (32 joints). Step shows "arms_raised"; lerp blends
/// "arms_raised" into "knee_bend".
pub fn humanoid(mode: Mode) -> Fixture<{ hum::NODE_COUNT }, { hum::POSE_COUNT }> {
    Fixture::new(&hum::POOL, mode, PoseIndex(1), PoseIndex(2))
}

impl<const N: usize, const P: usize> Fixture<N, P> {
    /// The fixture of `mode` (step to `from`, or lerp from `from` to `to`), with its
    /// state updated once, so each phase alone has valid input.
    ///
    /// # Panics
    ///
    /// When the update fails (a broken built-in rig).
    pub fn new(
        pool: &'static HierarchicalPosePool<'static, N, P>,
        mode: Mode,
        from: PoseIndex,
        to: PoseIndex,
    ) -> Self {
        let how = match mode {
            Mode::Step => Interpolation::Step(from),
            Mode::Lerp => Interpolation::Lerp {
                from,
                to,
                u: LERP_U,
            },
        };
        let mut state = HierarchyState::new(pool.hierarchy());
        state.update(pool, how).expect("built-in rig updates");
        Fixture {
            pool,
            how,
            state,
            other: to,
            frame: 0,
        }
    }

    /// Number of joints (the "per joint" divisor).
    pub const fn joints(&self) -> usize {
        N
    }

    /// Phase 1 alone: the sample pose from the pool's key poses.
    ///
    /// # Panics
    ///
    /// When interpolation fails (it cannot for the fixtures this module builds).
    #[inline]
    pub fn interpolate(&mut self) {
        self.state
            .interpolate(black_box(self.pool), black_box(self.how))
            .expect("built-in rig interpolates");
        black_box(&self.state);
    }

    /// Phase 2 alone: the local pose from the base pose and the sample.
    ///
    /// # Panics
    ///
    /// When concatenation fails (it cannot for the fixtures this module builds).
    #[inline]
    pub fn concat(&mut self) {
        self.state
            .concat(black_box(self.pool))
            .expect("built-in rig concatenates");
        black_box(&self.state);
    }

    /// Phase 3 alone: rebuild every local matrix from its description.
    #[inline]
    pub fn convert(&mut self) {
        self.state.convert(black_box(self.pool.euler_order()));
        black_box(&self.state);
    }

    /// Phase 4 alone: object matrices from local matrices.
    #[inline]
    pub fn fk(&mut self) {
        black_box(&mut self.state).forward_kinematics();
        black_box(&self.state);
    }

    /// The four phases: interpolate, concatenate, convert, forward kinematics.
    ///
    /// # Panics
    ///
    /// When the update fails (it cannot for the fixtures this module builds).
    #[inline]
    pub fn update(&mut self) {
        self.state
            .update(black_box(self.pool), black_box(self.how))
            .expect("built-in rig updates");
        black_box(&self.state);
    }

    /// The four phases on a frame unlike the last: lerp moves `u` to the next of
    /// [`MOVING_FRAMES`] values spread over (0, 1), step alternates between its key pose
    /// and the one lerp blends into. Every angle that differs between the two key poses
    /// then changes every frame, so the update can skip only the nodes that hold still
    /// (none on the arm), where [`Fixture::update`], showing the same frame again, finds
    /// every node as it left it.
    ///
    /// # Panics
    ///
    /// When the update fails (it cannot for the fixtures this module builds).
    #[inline]
    pub fn update_moving(&mut self) {
        self.frame = (self.frame + 1) % MOVING_FRAMES;
        let how = match self.how {
            Interpolation::Lerp { from, to, .. } => Interpolation::Lerp {
                from,
                to,
                u: (self.frame as f32 + 0.5) / MOVING_FRAMES as f32,
            },
            Interpolation::Step(_) if self.frame % 2 == 1 => Interpolation::Step(self.other),
            how => how,
        };
        self.state
            .update(black_box(self.pool), black_box(how))
            .expect("built-in rig updates");
        black_box(&self.state);
    }

    /// The sines and cosines that convert computes, alone: one `trig::sin_cos_deg` per
    /// non-zero Euler angle of the local pose (convert skips zero angles), so that convert's
    /// time can be split into trigonometry and the rest.
    #[inline]
    pub fn sincos(&mut self) {
        for pose in black_box(&self.state).local().spatial_poses {
            for angle in pose.rotation_deg {
                if angle != 0.0 {
                    black_box(armature_core::trig::sin_cos_deg(angle));
                }
            }
        }
    }

    /// The state as the last phase left it.
    pub fn state(&self) -> &HierarchyState<'static, N> {
        &self.state
    }

    /// Every node's local matrix.
    pub fn local_matrices(&self) -> [Mat4; N] {
        let local = self.state.local().spatial_poses;
        core::array::from_fn(|i| local[i].transform)
    }

    /// Every node's object matrix.
    pub fn object_matrices(&self) -> [Mat4; N] {
        let object = self.state.object().spatial_poses;
        core::array::from_fn(|i| object[i].transform)
    }

    /// A floor (bare products in layout `M`) over this fixture's hierarchy and local
    /// matrices.
    pub fn floor<M: Product>(&self) -> Floor<M, N> {
        Floor::new(self.pool.hierarchy(), &self.local_matrices())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Each phase alone must give what the full update gave, or timing it alone would time
    // something else.
    #[test]
    fn phases_alone_reproduce_the_update() {
        for mode in Mode::ALL {
            let mut f = humanoid(mode);
            let object = f.object_matrices();
            f.interpolate();
            f.concat();
            f.convert();
            f.fk();
            assert_eq!(f.object_matrices(), object);
            f.update();
            assert_eq!(f.object_matrices(), object);
        }
    }

    #[test]
    fn mode_names_round_trip() {
        for mode in Mode::ALL {
            assert_eq!(Mode::from_name(mode.name()), Some(mode));
        }
    }
}
