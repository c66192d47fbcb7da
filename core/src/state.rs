//! Hierarchy states: the sample, local-space, object-space and object-space inverse poses of
//! one hierarchy, and the four-phase update that fills them from a pose pool:
//! interpolate -> concatenate -> convert -> forward kinematics. Each phase is callable alone.
//!
//! Nodes whose channels are empty skip interpolation (their sample stays the identity) and
//! concatenation (their local pose is the base pose): exact shortcuts, since a pool never
//! holds key-pose values outside a node's channels.

use crate::hierarchy::{Hierarchy, NodeIndex};
use crate::kinematics::{self, KinematicsError};
use crate::math::Mat4;
use crate::pool::{HierarchicalPose, HierarchicalPoseMut, HierarchicalPosePool, PoseIndex};
use crate::pose::{Channels, EulerOrder, RestoreError, SpatialPose};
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
}

/// The interpolation mode alone, for choosing per state or per update.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum InterpolationMode {
    /// Hold each key pose until the next (the lab's).
    #[default]
    Step,
    /// Blend linearly towards the next key pose.
    Lerp,
}

impl InterpolationMode {
    /// The mode's name ("step" or "lerp").
    pub const fn name(self) -> &'static str {
        match self {
            InterpolationMode::Step => "step",
            InterpolationMode::Lerp => "lerp",
        }
    }
}

impl fmt::Display for InterpolationMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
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
    sample: [SpatialPose; N],
    local: [SpatialPose; N],
    object: [SpatialPose; N],
    object_inverse: [SpatialPose; N],
}

impl<'h, const N: usize> HierarchyState<'h, N> {
    /// A state with every pose the identity.
    pub const fn new(hierarchy: &'h Hierarchy<N>) -> Self {
        HierarchyState {
            hierarchy,
            sample: [SpatialPose::IDENTITY; N],
            local: [SpatialPose::IDENTITY; N],
            object: [SpatialPose::IDENTITY; N],
            object_inverse: [SpatialPose::IDENTITY; N],
        }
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
        let n = self.count();
        HierarchicalPoseMut::new(&mut self.local[..n])
    }

    /// The object-space pose, writable.
    pub fn object_mut(&mut self) -> HierarchicalPoseMut<'_> {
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
        // Pose 0 is the base pose; taken as a key pose it is "no change", the identity
        // delta (the lab shows "identity" as the key pose of a state in the base pose).
        let delta = |pose: PoseIndex| -> Result<Option<&[SpatialPose]>, StateError> {
            if pose == PoseIndex::BASE {
                return Ok(None);
            }
            pool.pose(pose)
                .map(|p| Some(p.spatial_poses))
                .ok_or(StateError::PoseOutOfRange { pose })
        };
        let at = |d: Option<&[SpatialPose]>, i: usize| d.map_or(SpatialPose::IDENTITY, |d| d[i]);
        match how {
            Interpolation::Step(key) => {
                let src = delta(key)?;
                for (i, sample) in self.sample[..n].iter_mut().enumerate() {
                    *sample = at(src, i);
                }
            }
            Interpolation::Lerp { from, to, u } => {
                let a = delta(from)?;
                let b = delta(to)?;
                let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
                let channels = pool.all_channels();
                for (i, (sample, ch)) in self.sample[..n].iter_mut().zip(channels).enumerate() {
                    let blend = if *ch == Channels::NONE {
                        SpatialPose::IDENTITY
                    } else {
                        at(a, i).lerp(&at(b, i), u)
                    };
                    // Field by field, so that the identity matrix is stored straight from
                    // registers rather than copied through the stack with the rest.
                    sample.transform = Mat4::IDENTITY;
                    sample.rotation_deg = blend.rotation_deg;
                    sample.scale = blend.scale;
                    sample.translation = blend.translation;
                }
            }
        }
        Ok(())
    }

    /// Phase 2: local pose = base pose ∘ sample pose.
    pub fn concat<const P: usize>(
        &mut self,
        pool: &HierarchicalPosePool<'_, N, P>,
    ) -> Result<(), StateError> {
        self.check_pool(pool)?;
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
        let n = self.count();
        HierarchicalPoseMut::new(&mut self.local[..n]).convert(order);
    }

    /// Phase 4: object space from local space.
    pub fn forward_kinematics(&mut self) {
        kinematics::forward_kinematics(self.hierarchy, &self.local, &mut self.object);
    }

    /// Forward kinematics for one node and its descendants only.
    pub fn forward_kinematics_subtree(&mut self, root: NodeIndex) {
        kinematics::forward_kinematics_subtree(self.hierarchy, root, &self.local, &mut self.object);
    }

    /// The four phases in order: interpolate, concatenate, convert, forward kinematics.
    pub fn update<const P: usize>(
        &mut self,
        pool: &HierarchicalPosePool<'_, N, P>,
        how: Interpolation,
    ) -> Result<(), StateError> {
        self.interpolate(pool, how)?;
        self.concat(pool)?;
        self.convert(pool.euler_order());
        self.forward_kinematics();
        Ok(())
    }

    /// The object-space inverse of every node, from the object pose.
    pub fn update_object_inverse(&mut self) -> Result<(), StateError> {
        kinematics::object_inverse(self.hierarchy, &self.object, &mut self.object_inverse)?;
        Ok(())
    }

    /// Inverse kinematics: local matrices from the object pose (computes the object-space
    /// inverse first), then the local descriptions restored from those matrices.
    pub fn inverse_kinematics(&mut self, order: EulerOrder) -> Result<(), StateError> {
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
