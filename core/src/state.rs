//! Hierarchy states: the sample, local-space, object-space and object-space inverse poses of
//! one hierarchy, and the four-phase update that fills them from a pose pool:
//! interpolate -> concatenate -> convert -> forward kinematics. Each phase is callable alone.
//!
//! Nodes whose channels are empty skip interpolation (their sample stays the identity) and
//! concatenation (their local pose is the base pose): exact shortcuts, since a pool never
//! holds key-pose values outside a node's channels.
//!
//! Four ways to sample between key poses ([`Interpolation`]): step, lerp, smoothstep (lerp
//! eased in and out, at rest on every key pose) and cubic (a C1 non-uniform Catmull-Rom
//! through the key poses, [`crate::curve`]). Each channel is blended on its own, the lab's
//! way, unless the state blends rotations as quaternions ([`RotationBlend::Quaternion`]):
//! then a joint with more than one rotation channel turns along slerp's great circle, or
//! the rotations' cubic ([`crate::quat::cubic`]), and comes back to Euler angles nearest to
//! the channel-by-channel blend. Single-axis joints are blended the same way in both.

use crate::curve::{self, catmull_rom_weights, smoothstep};
use crate::hierarchy::{Hierarchy, NodeIndex};
use crate::kinematics::{self, KinematicsError};
use crate::math::{Mat4, Vec3};
use crate::pool::{HierarchicalPose, HierarchicalPoseMut, HierarchicalPosePool, PoseIndex};
use crate::pose::{Channels, EulerOrder, RestoreError, SpatialPose};
use crate::quat::{self, Quat};
use core::fmt;

/// How the sample pose is made from the pool's key poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interpolation {
    /// A copy of one key pose (the lab's step interpolation).
    Step(PoseIndex),
    /// A blend from one key pose to another by `u` (0 gives `from`, 1 gives `to`).
    Lerp {
        /// The pose at `u = 0`.
        from: PoseIndex,
        /// The pose at `u = 1`.
        to: PoseIndex,
        /// The blend parameter; clamped to 0..1, NaN counts as 0.
        u: f32,
    },
    /// [`Interpolation::Lerp`] by [`smoothstep`]`(u)`: the same path, eased in and out, with
    /// zero velocity at both key poses.
    Smoothstep {
        /// The pose at `u = 0`.
        from: PoseIndex,
        /// The pose at `u = 1`.
        to: PoseIndex,
        /// The keyframe parameter; clamped to 0..1, NaN counts as 0.
        u: f32,
    },
    /// The non-uniform Catmull-Rom cubic from `poses[1]` (`u = 0`) to `poses[2]` (`u = 1`),
    /// its tangents taken over the neighbours `poses[0]` and `poses[3]`
    /// ([`crate::curve::catmull_rom_weights`]). It passes through every key pose exactly,
    /// and with each segment given its neighbours (as the clip controller does) velocity is
    /// continuous at every key pose.
    Cubic {
        /// The key poses before, at the start of, at the end of and after the segment.
        poses: [PoseIndex; 4],
        /// Seconds from `poses[0]` to `poses[1]`, from `poses[1]` to `poses[2]` (the
        /// segment) and from `poses[2]` to `poses[3]`.
        durations_s: [f32; 3],
        /// The segment parameter; clamped to 0..1, NaN counts as 0.
        u: f32,
    },
}

/// The interpolation mode alone, for choosing per state or per update.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum InterpolationMode {
    /// Hold each key pose until the next (the lab's).
    #[default]
    Step,
    /// Blend linearly towards the next key pose.
    Lerp,
    /// Blend towards the next key pose eased in and out (at rest on each key pose).
    Smoothstep,
    /// A C1 cubic through the key poses (Catmull-Rom, tangents scaled by the keyframes'
    /// durations).
    Cubic,
}

impl InterpolationMode {
    /// Every mode, in the order the viewer cycles through them.
    pub const ALL: [InterpolationMode; 4] = [
        InterpolationMode::Step,
        InterpolationMode::Lerp,
        InterpolationMode::Smoothstep,
        InterpolationMode::Cubic,
    ];

    /// The mode's name ("step", "lerp", "smoothstep" or "cubic").
    pub const fn name(self) -> &'static str {
        match self {
            InterpolationMode::Step => "step",
            InterpolationMode::Lerp => "lerp",
            InterpolationMode::Smoothstep => "smoothstep",
            InterpolationMode::Cubic => "cubic",
        }
    }

    /// The mode called `name` (one of [`InterpolationMode::name`]'s).
    pub fn from_name(name: &str) -> Option<InterpolationMode> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The next mode of [`InterpolationMode::ALL`], wrapping.
    pub const fn next(self) -> InterpolationMode {
        match self {
            InterpolationMode::Step => InterpolationMode::Lerp,
            InterpolationMode::Lerp => InterpolationMode::Smoothstep,
            InterpolationMode::Smoothstep => InterpolationMode::Cubic,
            InterpolationMode::Cubic => InterpolationMode::Step,
        }
    }
}

impl fmt::Display for InterpolationMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How a state blends the rotation of a joint with more than one rotation channel (a
/// single-axis joint's angle is blended on its own either way).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum RotationBlend {
    /// Each Euler angle on its own, as every other channel (the lab's; a bare state's).
    #[default]
    EulerAngles,
    /// As unit quaternions of the local rotations (base pose and key pose together), on the
    /// shorter arc: slerp for lerp and smoothstep, [`crate::quat::cubic`] for cubic; then
    /// back to the rig's Euler order nearest to the angle-by-angle blend
    /// ([`crate::quat::euler_near`]). What playback uses.
    Quaternion,
}

/// Why an update phase could not run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StateError {
    /// The pool describes a hierarchy with a different node count than the state's.
    HierarchyMismatch {
        /// The state's node count.
        state: usize,
        /// The pool's node count.
        pool: usize,
    },
    /// A key pose index beyond the pool.
    PoseOutOfRange {
        /// The index.
        pose: PoseIndex,
    },
    /// An inverse could not be formed.
    Kinematics(KinematicsError),
    /// A matrix could not be restored to a pose description.
    Restore {
        /// The node.
        node: NodeIndex,
        /// Why.
        error: RestoreError,
    },
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StateError::HierarchyMismatch { state, pool } => write!(
                f,
                "the pose pool has {pool} nodes but the hierarchy state {state}"
            ),
            StateError::PoseOutOfRange { pose } => write!(f, "key pose {pose} does not exist"),
            StateError::Kinematics(e) => write!(f, "{e}"),
            StateError::Restore { node, error } => write!(f, "node {node}: {error}"),
        }
    }
}

impl core::error::Error for StateError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            StateError::Kinematics(e) => Some(e),
            StateError::Restore { error, .. } => Some(error),
            _ => None,
        }
    }
}

impl From<KinematicsError> for StateError {
    fn from(e: KinematicsError) -> Self {
        StateError::Kinematics(e)
    }
}

/// The complete pose of one hierarchy at one time, in every space.
#[derive(Clone, Debug, PartialEq)]
pub struct HierarchyState<'h, const N: usize> {
    hierarchy: &'h Hierarchy<N>,
    rotations: RotationBlend,
    built: Built,
    sample: [SpatialPose; N],
    local: [SpatialPose; N],
    object: [SpatialPose; N],
    object_inverse: [SpatialPose; N],
}

/// Node `i` of a key-pose delta (`None`: the base pose, the identity delta).
fn at(d: Option<&[SpatialPose]>, i: usize) -> SpatialPose {
    d.and_then(|d| d.get(i))
        .copied()
        .unwrap_or(SpatialPose::IDENTITY)
}

/// Key pose `pose`'s deltas, `None` for pose 0: the base pose taken as a key pose is "no
/// change", the identity delta (the lab shows "identity" as the key pose of a state in the
/// base pose).
fn key_delta<'p, const N: usize, const P: usize>(
    pool: &'p HierarchicalPosePool<'_, N, P>,
    pose: PoseIndex,
) -> Result<Option<&'p [SpatialPose]>, StateError> {
    if pose == PoseIndex::BASE {
        return Ok(None);
    }
    pool.pose(pose)
        .map(|p| Some(p.spatial_poses))
        .ok_or(StateError::PoseOutOfRange { pose })
}

/// [`at`] by reference, so that a blend reads only the fields it needs.
fn at_ref(d: Option<&[SpatialPose]>, i: usize) -> &SpatialPose {
    match d.and_then(|d| d.get(i)) {
        Some(p) => p,
        None => &SpatialPose::IDENTITY,
    }
}

/// How [`HierarchyState::update`] makes the sample in one pass: a key pose copied, or two
/// blended angle by angle by `u` (already eased and in `0..=1`).
#[derive(Clone, Copy)]
enum Sampling<'a> {
    Copy(Option<&'a [SpatialPose]>),
    Blend(Option<&'a [SpatialPose]>, Option<&'a [SpatialPose]>, f32),
}

/// The Euler order in which [`HierarchyState::update`] last built every local matrix from
/// its description and every object matrix from those, or `None` once anything else may
/// have written the local or object poses (every other method that can clears it). While it
/// holds, a node whose new local description equals the stored one, bit for bit, already
/// has its matrix, and so does its object matrix when its parent's did not move: update
/// skips them. Not a cache beside the state: the state's own poses, trusted only while no
/// one else has had them.
#[derive(Clone, Copy, Debug)]
struct Built(Option<EulerOrder>);

/// Two states are equal when their poses are, whichever of them update could skip work in.
impl PartialEq for Built {
    fn eq(&self, _: &Built) -> bool {
        true
    }
}

/// True when the two descriptions are the same bits (so a -0 for a +0 counts as a change:
/// the matrix would differ in the sign of a zero). The differences are or-ed together and
/// tested once: nine branchless operations in registers rather than an array comparison,
/// which the compiler turns into a call to `memcmp`.
#[inline(always)]
fn same_description(a: &SpatialPose, b: &SpatialPose) -> bool {
    let mut diff = 0u32;
    for k in 0..3 {
        diff |= a.rotation_deg[k].to_bits() ^ b.rotation_deg[k].to_bits();
        diff |= a.scale[k].to_bits() ^ b.scale[k].to_bits();
        diff |= a.translation[k].to_bits() ^ b.translation[k].to_bits();
    }
    diff == 0
}

/// A multi-axis joint's rotation delta blended as quaternions of its local rotations
/// (`base` plus each key's delta), back as a delta; `euler` is the angle-by-angle blend.
fn rotation_delta<const M: usize>(
    base: Vec3,
    keys: &[Vec3; M],
    euler: Vec3,
    order: EulerOrder,
    channels: Channels,
    blend: impl FnOnce([Quat; M]) -> Quat,
) -> Vec3 {
    let plus = |d: &Vec3| [base[0] + d[0], base[1] + d[1], base[2] + d[2]];
    let full = quat::blend_rotation(
        &keys.map(|k| plus(&k)),
        plus(&euler),
        order,
        channels,
        blend,
    );
    if full == plus(&euler) {
        // No round trip was needed: the delta itself, not a sum and difference of it.
        return euler;
    }
    [full[0] - base[0], full[1] - base[1], full[2] - base[2]]
}

impl<'h, const N: usize> HierarchyState<'h, N> {
    /// A state with every pose the identity, blending every channel on its own
    /// ([`RotationBlend::EulerAngles`]).
    pub const fn new(hierarchy: &'h Hierarchy<N>) -> Self {
        HierarchyState {
            hierarchy,
            rotations: RotationBlend::EulerAngles,
            built: Built(None),
            sample: [SpatialPose::IDENTITY; N],
            local: [SpatialPose::IDENTITY; N],
            object: [SpatialPose::IDENTITY; N],
            object_inverse: [SpatialPose::IDENTITY; N],
        }
    }

    /// The same state blending multi-axis rotations by `rotations`.
    pub const fn with_rotation_blend(mut self, rotations: RotationBlend) -> Self {
        self.rotations = rotations;
        self
    }

    /// How multi-axis rotations are blended.
    pub const fn rotation_blend(&self) -> RotationBlend {
        self.rotations
    }

    /// Sets how multi-axis rotations are blended (from the next interpolation on).
    pub fn set_rotation_blend(&mut self, rotations: RotationBlend) {
        self.rotations = rotations;
    }

    /// The hierarchy this state describes.
    pub const fn hierarchy(&self) -> &'h Hierarchy<N> {
        self.hierarchy
    }

    fn count(&self) -> usize {
        self.hierarchy.count()
    }

    /// The sample pose (the interpolated key pose, a delta from the base pose).
    pub fn sample(&self) -> HierarchicalPose<'_> {
        HierarchicalPose::new(&self.sample[..self.count()])
    }

    /// The local-space pose (base pose with the sample on top), relative to each parent.
    pub fn local(&self) -> HierarchicalPose<'_> {
        HierarchicalPose::new(&self.local[..self.count()])
    }

    /// The object-space pose (relative to the root's parent).
    pub fn object(&self) -> HierarchicalPose<'_> {
        HierarchicalPose::new(&self.object[..self.count()])
    }

    /// The object-space inverse pose (valid after [`HierarchyState::update_object_inverse`]).
    pub fn object_inverse(&self) -> HierarchicalPose<'_> {
        HierarchicalPose::new(&self.object_inverse[..self.count()])
    }

    /// The sample pose, writable.
    pub fn sample_mut(&mut self) -> HierarchicalPoseMut<'_> {
        let n = self.count();
        HierarchicalPoseMut::new(&mut self.sample[..n])
    }

    /// The local-space pose, writable.
    pub fn local_mut(&mut self) -> HierarchicalPoseMut<'_> {
        self.built = Built(None);
        let n = self.count();
        HierarchicalPoseMut::new(&mut self.local[..n])
    }

    /// The object-space pose, writable.
    pub fn object_mut(&mut self) -> HierarchicalPoseMut<'_> {
        self.built = Built(None);
        let n = self.count();
        HierarchicalPoseMut::new(&mut self.object[..n])
    }

    /// Object-space position of `node` (the translation of its object matrix).
    pub fn object_position(&self, node: NodeIndex) -> Option<[f32; 3]> {
        self.object().get(node).map(|p| p.transform.translation())
    }

    fn check_pool<const P: usize>(
        &self,
        pool: &HierarchicalPosePool<'_, N, P>,
    ) -> Result<(), StateError> {
        if pool.node_count() != self.count() {
            return Err(StateError::HierarchyMismatch {
                state: self.count(),
                pool: pool.node_count(),
            });
        }
        Ok(())
    }

    /// Phase 1: fill the sample pose from the pool's key poses. Pose 0 (the base pose)
    /// counts as the identity delta here, so `Step(PoseIndex::BASE)` shows the base pose.
    pub fn interpolate<const P: usize>(
        &mut self,
        pool: &HierarchicalPosePool<'_, N, P>,
        how: Interpolation,
    ) -> Result<(), StateError> {
        self.check_pool(pool)?;
        let n = self.count();
        let delta = |pose: PoseIndex| key_delta(pool, pose);
        match how {
            Interpolation::Step(key) => {
                let src = delta(key)?;
                for (i, sample) in self.sample[..n].iter_mut().enumerate() {
                    *sample = at(src, i);
                }
            }
            Interpolation::Lerp { from, to, u } => {
                let u = curve::unit(u);
                self.blend_two(pool, delta(from)?, delta(to)?, u);
            }
            Interpolation::Smoothstep { from, to, u } => {
                self.blend_two(pool, delta(from)?, delta(to)?, smoothstep(u));
            }
            Interpolation::Cubic {
                poses,
                durations_s,
                u,
            } => {
                let keys = [
                    delta(poses[0])?,
                    delta(poses[1])?,
                    delta(poses[2])?,
                    delta(poses[3])?,
                ];
                self.blend_cubic(pool, keys, durations_s, curve::unit(u));
            }
        }
        Ok(())
    }

    /// Lerp (and smoothstep, whose eased parameter it is given) of two key-pose deltas into
    /// the sample, `u` already in `0..=1`.
    fn blend_two<const P: usize>(
        &mut self,
        pool: &HierarchicalPosePool<'_, N, P>,
        a: Option<&[SpatialPose]>,
        b: Option<&[SpatialPose]>,
        u: f32,
    ) {
        self.fill_sample(pool, u, |i, ch, quaternion| {
            let (x, y) = (at(a, i), at(b, i));
            let mut blend = x.lerp(&y, u);
            if let Some((base, order)) = quaternion {
                blend.rotation_deg = rotation_delta(
                    base,
                    &[x.rotation_deg, y.rotation_deg],
                    blend.rotation_deg,
                    order,
                    ch,
                    |[qa, qb]| qa.slerp(qb, u),
                );
            }
            blend
        });
    }

    /// The cubic through four key-pose deltas into the sample, `u` already in `0..=1`.
    fn blend_cubic<const P: usize>(
        &mut self,
        pool: &HierarchicalPosePool<'_, N, P>,
        keys: [Option<&[SpatialPose]>; 4],
        durations_s: [f32; 3],
        u: f32,
    ) {
        let w = catmull_rom_weights(u, durations_s);
        self.fill_sample(pool, u, |i, ch, quaternion| {
            let p = keys.map(|k| at(k, i));
            // A value the four keys share is kept as it is: the weights sum to 1 only up to
            // rounding, and a joint at rest (or a scale of 1) must stay exact.
            let channel = |get: fn(&SpatialPose) -> Vec3, a: usize| {
                let v = p.map(|k| get(&k)[a]);
                if v[1..].iter().all(|x| *x == v[0]) {
                    v[0]
                } else {
                    curve::cubic(v, w)
                }
            };
            let mut out = SpatialPose::IDENTITY;
            for a in 0..3 {
                out.rotation_deg[a] = channel(|k| k.rotation_deg, a);
                out.scale[a] = channel(|k| k.scale, a);
                out.translation[a] = channel(|k| k.translation, a);
            }
            if let Some((base, order)) = quaternion {
                out.rotation_deg = rotation_delta(
                    base,
                    &p.map(|k| k.rotation_deg),
                    out.rotation_deg,
                    order,
                    ch,
                    |q| quat::cubic(q, durations_s, u),
                );
            }
            out
        });
    }

    /// Fills the sample node by node with `blend(node, channels, quaternion)`; nodes without
    /// channels get the identity. `quaternion` is the node's base rotation and the Euler
    /// order when its rotation is to blend as a quaternion: a multi-axis node of a state
    /// that says so, strictly between the keys (at `u` 0 and 1 the keys are exact already).
    fn fill_sample<const P: usize>(
        &mut self,
        pool: &HierarchicalPosePool<'_, N, P>,
        u: f32,
        mut blend: impl FnMut(usize, Channels, Option<(Vec3, EulerOrder)>) -> SpatialPose,
    ) {
        let n = self.count();
        let quaternions = self.blends_quaternions(pool, u);
        let base = pool.base_pose().spatial_poses;
        let order = pool.euler_order();
        for (i, (sample, ch)) in self.sample[..n]
            .iter_mut()
            .zip(pool.all_channels())
            .enumerate()
        {
            let out = if *ch == Channels::NONE {
                SpatialPose::IDENTITY
            } else {
                let quaternion = (quaternions && ch.rotation_axis_count() > 1)
                    .then(|| (base.get(i).map_or([0.0; 3], |b| b.rotation_deg), order));
                blend(i, *ch, quaternion)
            };
            // Field by field, so that the identity matrix is stored straight from
            // registers rather than copied through the stack with the rest.
            sample.transform = Mat4::IDENTITY;
            sample.rotation_deg = out.rotation_deg;
            sample.scale = out.scale;
            sample.translation = out.translation;
        }
    }

    /// True when a blend at `u` turns multi-axis rotations as quaternions: a state that
    /// says so, a pool with such nodes, strictly between the keys (at `u` 0 and 1 the keys
    /// are exact already).
    fn blends_quaternions<const P: usize>(
        &self,
        pool: &HierarchicalPosePool<'_, N, P>,
        u: f32,
    ) -> bool {
        self.rotations == RotationBlend::Quaternion
            && pool.has_multi_axis_rotations()
            && u > 0.0
            && u < 1.0
    }

    /// Phase 2: local pose = base pose ∘ sample pose.
    pub fn concat<const P: usize>(
        &mut self,
        pool: &HierarchicalPosePool<'_, N, P>,
    ) -> Result<(), StateError> {
        self.check_pool(pool)?;
        self.built = Built(None);
        let base = pool.base_pose().spatial_poses;
        let channels = pool.all_channels();
        let n = self.count();
        for ((local, sample), (b, ch)) in self.local[..n]
            .iter_mut()
            .zip(&self.sample[..n])
            .zip(base.iter().zip(channels))
        {
            if *ch == Channels::NONE {
                *local = *b;
            } else {
                // Field by field, as in interpolate: the identity matrix then goes straight
                // from registers to memory.
                let sum = b.concat(sample);
                local.transform = Mat4::IDENTITY;
                local.rotation_deg = sum.rotation_deg;
                local.scale = sum.scale;
                local.translation = sum.translation;
            }
        }
        Ok(())
    }

    /// Phase 3: rebuild the local matrices from their descriptions.
    pub fn convert(&mut self, order: EulerOrder) {
        self.built = Built(None);
        let n = self.count();
        HierarchicalPoseMut::new(&mut self.local[..n]).convert(order);
    }

    /// Phase 4: object space from local space.
    pub fn forward_kinematics(&mut self) {
        self.built = Built(None);
        kinematics::forward_kinematics(self.hierarchy, &self.local, &mut self.object);
    }

    /// Forward kinematics for one node and its descendants only.
    pub fn forward_kinematics_subtree(&mut self, root: NodeIndex) {
        self.built = Built(None);
        kinematics::forward_kinematics_subtree(self.hierarchy, root, &self.local, &mut self.object);
    }

    /// The four phases in order: interpolate, concatenate, convert, forward kinematics.
    ///
    /// Step, lerp and smoothstep blended angle by angle run them node by node in one pass,
    /// and skip what did not change since the last update: a node whose local description
    /// comes out the same bits keeps its local matrix, and its object matrix too unless its
    /// parent's moved. The result is the phases' one after the other, bit for bit; anything
    /// that writes the local or object poses in between (their `_mut` views, the phases
    /// alone, inverse kinematics) makes the next update rebuild every node.
    pub fn update<const P: usize>(
        &mut self,
        pool: &HierarchicalPosePool<'_, N, P>,
        how: Interpolation,
    ) -> Result<(), StateError> {
        self.check_pool(pool)?;
        let sampling = match how {
            Interpolation::Step(key) => Some(Sampling::Copy(key_delta(pool, key)?)),
            Interpolation::Lerp { from, to, u } => Some(Sampling::Blend(
                key_delta(pool, from)?,
                key_delta(pool, to)?,
                curve::unit(u),
            )),
            Interpolation::Smoothstep { from, to, u } => Some(Sampling::Blend(
                key_delta(pool, from)?,
                key_delta(pool, to)?,
                smoothstep(u),
            )),
            Interpolation::Cubic { .. } => None,
        };
        match sampling {
            Some(Sampling::Blend(_, _, u)) if self.blends_quaternions(pool, u) => {}
            Some(sampling) => {
                self.update_in_one_pass(pool, sampling);
                return Ok(());
            }
            None => {}
        }
        self.interpolate(pool, how)?;
        self.concat(pool)?;
        self.convert(pool.euler_order());
        self.forward_kinematics();
        self.built = Built(Some(pool.euler_order()));
        Ok(())
    }

    /// The four phases node by node, for step and the angle-by-angle blends; see
    /// [`HierarchyState::update`].
    fn update_in_one_pass<const P: usize>(
        &mut self,
        pool: &HierarchicalPosePool<'_, N, P>,
        sampling: Sampling<'_>,
    ) {
        let base = pool.base_pose().spatial_poses;
        let channels = pool.all_channels();
        let order = pool.euler_order();
        let nodes = self.hierarchy.nodes();
        let n = self
            .count()
            .min(base.len())
            .min(channels.len())
            .min(nodes.len());
        let built = self.built.0 == Some(order);
        // Which nodes' object matrices this pass rebuilt (their children's must follow).
        let mut moved = [false; N];
        for i in 0..n {
            let (ch, b) = (channels[i], &base[i]);
            // Phase 1, the sample, written and handed on to phase 2 from registers rather
            // than read back through loads that would straddle the stores. One loop for
            // both kinds of sampling (a branch the predictor always gets right): a loop
            // apiece would hold a second copy of convert's six Euler orders, 1 KB of the
            // firmware's flash.
            let sample = &mut self.sample[i];
            let sv = match sampling {
                Sampling::Copy(src) => {
                    *sample = *at_ref(src, i);
                    *sample
                }
                Sampling::Blend(x, y, u) => {
                    let out = if ch == Channels::NONE {
                        SpatialPose::IDENTITY
                    } else {
                        at_ref(x, i).lerp(at_ref(y, i), u)
                    };
                    // Field by field, as in fill_sample.
                    sample.transform = Mat4::IDENTITY;
                    sample.rotation_deg = out.rotation_deg;
                    sample.scale = out.scale;
                    sample.translation = out.translation;
                    out
                }
            };
            // Phase 2, the local description; phase 3 only when it changed.
            let l = if ch == Channels::NONE {
                *b
            } else {
                b.concat(&sv)
            };
            let local = &mut self.local[i];
            let changed = !(built && same_description(&l, local));
            if changed {
                local.rotation_deg = l.rotation_deg;
                local.scale = l.scale;
                local.translation = l.translation;
                local.transform = l.transform_in(order);
            }
            // Phase 4 when the local matrix or the parent's object matrix changed.
            let parent = nodes[i].parent.map(NodeIndex::get);
            if changed || parent.is_some_and(|p| moved[p]) {
                moved[i] = true;
                let (done, rest) = self.object.split_at_mut(i);
                rest[0].transform = match parent {
                    None => local.transform,
                    Some(p) => done[p].transform.mul_affine(&local.transform),
                };
            }
        }
        self.built = Built(Some(order));
    }

    /// The object-space inverse of every node, from the object pose.
    pub fn update_object_inverse(&mut self) -> Result<(), StateError> {
        kinematics::object_inverse(self.hierarchy, &self.object, &mut self.object_inverse)?;
        Ok(())
    }

    /// Inverse kinematics: local matrices from the object pose (computes the object-space
    /// inverse first), then the local descriptions restored from those matrices.
    pub fn inverse_kinematics(&mut self, order: EulerOrder) -> Result<(), StateError> {
        self.built = Built(None);
        self.update_object_inverse()?;
        kinematics::inverse_kinematics(
            self.hierarchy,
            &self.object,
            &self.object_inverse,
            &mut self.local,
        );
        let n = self.count();
        HierarchicalPoseMut::new(&mut self.local[..n])
            .restore(order)
            .map_err(|(node, error)| StateError::Restore { node, error })
    }
}
