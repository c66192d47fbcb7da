//! The blend operations of the animation course on spatial and hierarchical poses:
//! identity, copy, invert, concat, lerp, scale by a weight, the N-pose weighted blend, the
//! additive layer (apply `layer − reference` on top of a pose) and the masked (partial)
//! blend with per-joint weights.
//!
//! On one spatial pose each is a function. On a hierarchical pose each is a small job in
//! the manner of ozz-animation's `BlendingJob`: a struct of explicit inputs and one output,
//! [`validate`](LerpJob::validate)d once (slice lengths, weights), which gives a [`Ready`]
//! job whose `run` cannot fail. Jobs write into a `target` slice of spatial poses; those
//! with one pose operand take it from the target and leave the result there (`target = target
//! ∘ delta`, `target = lerp(target, to, u)`), so playback blends a layer into a state's local
//! pose in place. Matrices are never blended: every output's matrix is the identity until
//! the state's convert phase rebuilds it.
//!
//! Conventions are the lab's: concat adds Euler angles, multiplies scales and adds
//! translations, and invert is its inverse (negated angles and translation, reciprocal
//! scale). Lerp, scale and the weighted blends blend each channel on its own, except the
//! rotations of joints with more than one rotation channel when [`Rotations`] says
//! [`RotationBlend::Quaternion`]: those are slerped (and averaged as quaternions for the
//! N-pose blend) and come back to Euler angles nearest to the angle-by-angle blend. Weights
//! of exactly 0 and 1 give their input exactly, so a mask selects exactly its joints.

use crate::curve;
use crate::math::{Mat4, Vec3};
use crate::pool::{HierarchicalPose, HierarchicalPosePool};
use crate::pose::{Channels, EulerOrder, SpatialPose};
use crate::quat::{self, Quat};
use crate::state::RotationBlend;
use core::fmt;

/// How a blend treats one joint's rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum JointRotation {
    /// Each Euler angle on its own.
    #[default]
    Angles,
    /// As a quaternion of the rotation in `order`, for a joint that animates the rotation
    /// axes of `channels` (the others keep the angle-by-angle result).
    Quaternion {
        /// The rig's Euler order.
        order: EulerOrder,
        /// The joint's channels.
        channels: Channels,
    },
}

/// How a hierarchical blend treats rotations, joint by joint: as the rig's channels and
/// the state's [`RotationBlend`] say.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotations<'a> {
    /// Angle by angle, or as quaternions for joints with more than one rotation channel.
    pub blend: RotationBlend,
    /// The rig's Euler order.
    pub order: EulerOrder,
    /// Every joint's channels (one per joint of the poses blended, for quaternions).
    pub channels: &'a [Channels],
}

impl<'a> Rotations<'a> {
    /// Every rotation angle by angle.
    pub const ANGLES: Rotations<'static> = Rotations {
        blend: RotationBlend::EulerAngles,
        order: EulerOrder::Xyz,
        channels: &[],
    };

    /// The rule for the joints of `pool`.
    pub fn of<const N: usize, const P: usize>(
        pool: &'a HierarchicalPosePool<'_, N, P>,
        blend: RotationBlend,
    ) -> Rotations<'a> {
        Rotations {
            blend,
            order: pool.euler_order(),
            channels: pool.all_channels(),
        }
    }

    /// The rule for joint `j`.
    pub fn joint(&self, j: usize) -> JointRotation {
        match (self.blend, self.channels.get(j)) {
            (RotationBlend::Quaternion, Some(&channels)) if channels.rotation_axis_count() > 1 => {
                JointRotation::Quaternion {
                    order: self.order,
                    channels,
                }
            }
            _ => JointRotation::Angles,
        }
    }

    fn check(&self, joints: usize) -> Result<(), BlendError> {
        if self.blend == RotationBlend::Quaternion {
            same_length("channels", self.channels.len(), joints)?;
        }
        Ok(())
    }
}

/// Why a blend job cannot run. `Display` prints no floating-point number.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum BlendError {
    /// An input has another joint count than the target.
    Length {
        /// Which input.
        input: &'static str,
        /// The target's joint count.
        expected: usize,
        /// The input's.
        found: usize,
    },
    /// A weight or parameter is NaN or infinite, or outside its range.
    Weight {
        /// Which one.
        input: &'static str,
        /// Its value.
        value: f32,
    },
    /// The N-pose blend was given no pose.
    NoLayers,
}

impl fmt::Display for BlendError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BlendError::Length {
                input,
                expected,
                found,
            } => write!(f, "{input} has {found} joints, the target {expected}"),
            BlendError::Weight { input, .. } => {
                write!(f, "{input} is not a finite number in its range")
            }
            BlendError::NoLayers => f.write_str("an N-pose blend needs at least one pose"),
        }
    }
}

impl core::error::Error for BlendError {}

fn same_length(input: &'static str, found: usize, expected: usize) -> Result<(), BlendError> {
    if found == expected {
        Ok(())
    } else {
        Err(BlendError::Length {
            input,
            expected,
            found,
        })
    }
}

fn weight_in(
    input: &'static str,
    value: f32,
    range: core::ops::RangeInclusive<f32>,
) -> Result<(), BlendError> {
    if value.is_finite() && range.contains(&value) {
        Ok(())
    } else {
        Err(BlendError::Weight { input, value })
    }
}

fn weights_in(
    input: &'static str,
    values: &[f32],
    range: core::ops::RangeInclusive<f32>,
) -> Result<(), BlendError> {
    values
        .iter()
        .try_for_each(|&w| weight_in(input, w, range.clone()))
}

// ----- spatial poses ------------------------------------------------------------------------

/// The identity pose: no rotation, unit scale, no translation.
pub const fn identity() -> SpatialPose {
    SpatialPose::IDENTITY
}

/// The concat inverse: `concat(p, invert(p))` is the identity (for a finite `p` with no
/// zero scale; a zero scale inverts to an infinite one).
pub fn invert(p: &SpatialPose) -> SpatialPose {
    let mut out = SpatialPose::IDENTITY;
    for a in 0..3 {
        out.rotation_deg[a] = -p.rotation_deg[a];
        out.scale[a] = 1.0 / p.scale[a];
        out.translation[a] = -p.translation[a];
    }
    out
}

/// `base` followed by `delta`: the lab's concat (angles add, scales multiply, translations
/// add).
pub fn concat(base: &SpatialPose, delta: &SpatialPose) -> SpatialPose {
    base.concat(delta)
}

/// From `a` (`u = 0`) to `b` (`u = 1`); `u` outside `0..=1` extrapolates. Exactly `a` at 0
/// and exactly `b` at 1 (matrices aside, which come out the identity).
pub fn lerp(a: &SpatialPose, b: &SpatialPose, u: f32, rotation: JointRotation) -> SpatialPose {
    if u == 0.0 {
        return unconverted(a);
    }
    if u == 1.0 {
        return unconverted(b);
    }
    let mut out = a.lerp(b, u);
    if let JointRotation::Quaternion { order, channels } = rotation {
        out.rotation_deg = quat::blend_rotation(
            &[a.rotation_deg, b.rotation_deg],
            out.rotation_deg,
            order,
            channels,
            |[qa, qb]| qa.slerp(qb, u),
        );
    }
    out
}

/// `p` scaled by `weight`: the lerp from the identity to `p`, so 0 gives the identity, 1
/// gives `p`, 2 applies it twice (for angles and translations; scale is lerped).
pub fn scale(p: &SpatialPose, weight: f32, rotation: JointRotation) -> SpatialPose {
    lerp(&SpatialPose::IDENTITY, p, weight, rotation)
}

/// The delta that takes `reference` to `layer` (the lab's deconcat), with a scale ratio of
/// 1 where the reference's scale is zero (no ratio exists there).
pub fn difference(layer: &SpatialPose, reference: &SpatialPose) -> SpatialPose {
    let mut out = layer.deconcat(reference);
    for (s, r) in out.scale.iter_mut().zip(reference.scale) {
        if r == 0.0 || !s.is_finite() {
            *s = 1.0;
        }
    }
    out.transform = Mat4::IDENTITY;
    out
}

/// The additive layer: `base` followed by `weight` times the change from `reference` to
/// `layer`. With `layer` equal to `reference` it is `base` exactly.
pub fn additive(
    base: &SpatialPose,
    layer: &SpatialPose,
    reference: &SpatialPose,
    weight: f32,
    rotation: JointRotation,
) -> SpatialPose {
    if weight == 0.0 {
        return unconverted(base);
    }
    base.concat(&scale(&difference(layer, reference), weight, rotation))
}

/// `p` with the identity matrix, as every blend output has.
fn unconverted(p: &SpatialPose) -> SpatialPose {
    SpatialPose {
        transform: Mat4::IDENTITY,
        ..*p
    }
}

// ----- jobs ---------------------------------------------------------------------------------

/// A job that has passed its validation: `run` it.
#[derive(Debug)]
pub struct Ready<J>(J);

/// Every joint's pose becomes the identity.
#[derive(Debug)]
pub struct IdentityJob<'a> {
    /// The output.
    pub target: &'a mut [SpatialPose],
}

impl<'a> IdentityJob<'a> {
    /// Always valid.
    pub fn validate(self) -> Result<Ready<Self>, BlendError> {
        Ok(Ready(self))
    }
}

impl Ready<IdentityJob<'_>> {
    /// Runs the job.
    pub fn run(self) {
        self.0.target.iter_mut().for_each(SpatialPose::reset);
    }
}

/// The target becomes a copy of `source`.
#[derive(Debug)]
pub struct CopyJob<'a> {
    /// The input.
    pub source: HierarchicalPose<'a>,
    /// The output.
    pub target: &'a mut [SpatialPose],
}

impl<'a> CopyJob<'a> {
    /// Checks that `source` has the target's joint count.
    pub fn validate(self) -> Result<Ready<Self>, BlendError> {
        same_length("source", self.source.len(), self.target.len())?;
        Ok(Ready(self))
    }
}

impl Ready<CopyJob<'_>> {
    /// Runs the job.
    pub fn run(self) {
        let CopyJob { source, target } = self.0;
        target.copy_from_slice(source.spatial_poses);
    }
}

/// Every joint's pose of the target is replaced by its [`invert`]ed pose.
#[derive(Debug)]
pub struct InvertJob<'a> {
    /// The input and the output.
    pub target: &'a mut [SpatialPose],
}

impl<'a> InvertJob<'a> {
    /// Always valid.
    pub fn validate(self) -> Result<Ready<Self>, BlendError> {
        Ok(Ready(self))
    }
}

impl Ready<InvertJob<'_>> {
    /// Runs the job.
    pub fn run(self) {
        for p in self.0.target.iter_mut() {
            *p = invert(p);
        }
    }
}

/// `target = target ∘ delta`, joint by joint ([`concat`]).
#[derive(Debug)]
pub struct ConcatJob<'a> {
    /// The delta applied on top.
    pub delta: HierarchicalPose<'a>,
    /// The base pose in, the result out.
    pub target: &'a mut [SpatialPose],
}

impl<'a> ConcatJob<'a> {
    /// Checks that `delta` has the target's joint count.
    pub fn validate(self) -> Result<Ready<Self>, BlendError> {
        same_length("delta", self.delta.len(), self.target.len())?;
        Ok(Ready(self))
    }
}

impl Ready<ConcatJob<'_>> {
    /// Runs the job.
    pub fn run(self) {
        let ConcatJob { delta, target } = self.0;
        for (t, d) in target.iter_mut().zip(delta.spatial_poses) {
            *t = t.concat(d);
        }
    }
}

/// `target = lerp(target, to, u)`, joint by joint ([`lerp`]).
#[derive(Debug)]
pub struct LerpJob<'a> {
    /// The pose at `u = 1`.
    pub to: HierarchicalPose<'a>,
    /// The blend parameter, `0..=1`.
    pub u: f32,
    /// How rotations blend.
    pub rotations: Rotations<'a>,
    /// The pose at `u = 0` in, the blend out.
    pub target: &'a mut [SpatialPose],
}

impl<'a> LerpJob<'a> {
    /// Checks the joint counts and that `u` is a finite number in `0..=1`.
    pub fn validate(self) -> Result<Ready<Self>, BlendError> {
        same_length("to", self.to.len(), self.target.len())?;
        self.rotations.check(self.target.len())?;
        weight_in("u", self.u, 0.0..=1.0)?;
        Ok(Ready(self))
    }
}

impl Ready<LerpJob<'_>> {
    /// Runs the job.
    pub fn run(self) {
        let LerpJob {
            to,
            u,
            rotations,
            target,
        } = self.0;
        for (j, (t, b)) in target.iter_mut().zip(to.spatial_poses).enumerate() {
            *t = lerp(t, b, u, rotations.joint(j));
        }
    }
}

/// Every joint's pose of the target is [`scale`]d by `weight`.
#[derive(Debug)]
pub struct ScaleJob<'a> {
    /// The factor: any finite number (0 gives the identity, 1 the pose).
    pub weight: f32,
    /// How rotations blend.
    pub rotations: Rotations<'a>,
    /// The pose in, the scaled pose out.
    pub target: &'a mut [SpatialPose],
}

impl<'a> ScaleJob<'a> {
    /// Checks that the weight is finite.
    pub fn validate(self) -> Result<Ready<Self>, BlendError> {
        self.rotations.check(self.target.len())?;
        weight_in("weight", self.weight, f32::MIN..=f32::MAX)?;
        Ok(Ready(self))
    }
}

impl Ready<ScaleJob<'_>> {
    /// Runs the job.
    pub fn run(self) {
        let ScaleJob {
            weight,
            rotations,
            target,
        } = self.0;
        for (j, t) in target.iter_mut().enumerate() {
            *t = scale(t, weight, rotations.joint(j));
        }
    }
}

/// One pose of an N-pose blend, with its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeightedPose<'a> {
    /// The pose.
    pub pose: HierarchicalPose<'a>,
    /// Its weight: finite, not negative.
    pub weight: f32,
    /// Per-joint factors on the weight (each `0..=1`), or `None` for 1 everywhere.
    pub joint_weights: Option<&'a [f32]>,
}

/// The N-pose weighted blend, ozz-animation's way: joint by joint, every pose weighted by
/// its weight times its joint weight, normalised by their sum. Where that sum is below
/// `threshold`, the `rest` pose makes up the difference, so a joint no pose speaks for
/// comes out at rest. A joint only one pose (or only the rest pose) weighs in on is that
/// pose exactly.
///
/// Rotations of quaternion joints are the normalised weighted sum of their quaternions, each
/// turned to the first one's hemisphere (the shorter arcs), back to Euler angles nearest to
/// the weighted Euler angles.
#[derive(Debug)]
pub struct WeightedBlendJob<'a> {
    /// The poses blended.
    pub layers: &'a [WeightedPose<'a>],
    /// The pose that makes up a total weight below `threshold`.
    pub rest: HierarchicalPose<'a>,
    /// The least total weight a joint is blended with: positive, finite.
    pub threshold: f32,
    /// How rotations blend.
    pub rotations: Rotations<'a>,
    /// The output.
    pub target: &'a mut [SpatialPose],
}

impl<'a> WeightedBlendJob<'a> {
    /// Checks that there is a pose, that every pose and joint weight list has the target's
    /// joint count, and the weights and threshold.
    pub fn validate(self) -> Result<Ready<Self>, BlendError> {
        let n = self.target.len();
        if self.layers.is_empty() {
            return Err(BlendError::NoLayers);
        }
        same_length("rest", self.rest.len(), n)?;
        self.rotations.check(n)?;
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(BlendError::Weight {
                input: "threshold",
                value: self.threshold,
            });
        }
        for layer in self.layers {
            same_length("a layer", layer.pose.len(), n)?;
            weight_in("a layer's weight", layer.weight, 0.0..=f32::MAX)?;
            if let Some(w) = layer.joint_weights {
                same_length("joint weights", w.len(), n)?;
                weights_in("a joint weight", w, 0.0..=1.0)?;
            }
        }
        Ok(Ready(self))
    }
}

impl Ready<WeightedBlendJob<'_>> {
    /// Runs the job.
    pub fn run(self) {
        let WeightedBlendJob {
            layers,
            rest,
            threshold,
            rotations,
            target,
        } = self.0;
        for (j, t) in target.iter_mut().enumerate() {
            let weight_of = |l: &WeightedPose<'_>| {
                l.weight
                    * l.joint_weights
                        .and_then(|w| w.get(j))
                        .copied()
                        .unwrap_or(1.0)
            };
            let rest_pose = rest.spatial_poses.get(j).copied().unwrap_or_default();
            let total: f32 = layers.iter().map(weight_of).sum();
            let rest_weight = if total < threshold {
                threshold - total
            } else {
                0.0
            };
            // (pose, weight) of every contributor, the rest pose last.
            let contributors = || {
                layers
                    .iter()
                    .map(move |l| {
                        (
                            l.pose.spatial_poses.get(j).copied().unwrap_or_default(),
                            weight_of(l),
                        )
                    })
                    .chain(core::iter::once((rest_pose, rest_weight)))
                    .filter(|(_, w)| *w > 0.0)
            };
            let mut only = contributors();
            let (Some((first, _)), None) = (only.next(), only.next()) else {
                *t = weighted(contributors, total + rest_weight, rotations.joint(j));
                continue;
            };
            *t = unconverted(&first);
        }
    }
}

/// The weighted mean of two or more contributors (see [`WeightedBlendJob`]).
fn weighted<I: Iterator<Item = (SpatialPose, f32)>>(
    contributors: impl Fn() -> I,
    total: f32,
    rotation: JointRotation,
) -> SpatialPose {
    let inv = 1.0 / total;
    let mut out = SpatialPose::new([0.0; 3], [0.0; 3], [0.0; 3]);
    for (p, w) in contributors() {
        let k = w * inv;
        for a in 0..3 {
            out.rotation_deg[a] += p.rotation_deg[a] * k;
            out.scale[a] += p.scale[a] * k;
            out.translation[a] += p.translation[a] * k;
        }
    }
    if let JointRotation::Quaternion { order, channels } = rotation {
        if quat::moving_axes(|| contributors().map(|(p, _)| p.rotation_deg)) > 1 {
            let mut first: Option<Quat> = None;
            let mut sum = Quat {
                w: 0.0,
                v: [0.0; 3],
            };
            for (p, w) in contributors() {
                let mut q = Quat::from_euler(p.rotation_deg, order);
                let q0 = *first.get_or_insert(q);
                if q.dot(q0) < 0.0 {
                    q = q.negated();
                }
                sum = Quat {
                    w: sum.w + q.w * w,
                    v: add_scaled(sum.v, q.v, w),
                };
            }
            out.rotation_deg =
                quat::back_to_euler(sum.normalized(), out.rotation_deg, order, channels);
        }
    }
    out
}

fn add_scaled(a: Vec3, b: Vec3, k: f32) -> Vec3 {
    [a[0] + b[0] * k, a[1] + b[1] * k, a[2] + b[2] * k]
}

/// The additive layer: `target = target ∘ (weight · (layer − reference))`, joint by joint
/// ([`additive`]), each joint's weight times its joint weight. A layer equal to its
/// reference leaves the target exactly as it was, as does a weight of 0.
#[derive(Debug)]
pub struct AdditiveJob<'a> {
    /// The layer's pose.
    pub layer: HierarchicalPose<'a>,
    /// What the layer's pose is a change from (for a key pose's layer, the base pose).
    pub reference: HierarchicalPose<'a>,
    /// How much of the change: any finite number (1 is all of it, −1 takes it away).
    pub weight: f32,
    /// Per-joint factors on the weight (each `0..=1`), or `None` for 1 everywhere.
    pub joint_weights: Option<&'a [f32]>,
    /// How the change is scaled by the weight.
    pub rotations: Rotations<'a>,
    /// The pose in, the pose with the layer on top out.
    pub target: &'a mut [SpatialPose],
}

impl<'a> AdditiveJob<'a> {
    /// Checks the joint counts and the weights.
    pub fn validate(self) -> Result<Ready<Self>, BlendError> {
        let n = self.target.len();
        same_length("layer", self.layer.len(), n)?;
        same_length("reference", self.reference.len(), n)?;
        self.rotations.check(n)?;
        weight_in("weight", self.weight, f32::MIN..=f32::MAX)?;
        if let Some(w) = self.joint_weights {
            same_length("joint weights", w.len(), n)?;
            weights_in("a joint weight", w, 0.0..=1.0)?;
        }
        Ok(Ready(self))
    }
}

impl Ready<AdditiveJob<'_>> {
    /// Runs the job.
    pub fn run(self) {
        let AdditiveJob {
            layer,
            reference,
            weight,
            joint_weights,
            rotations,
            target,
        } = self.0;
        for (j, ((t, l), r)) in target
            .iter_mut()
            .zip(layer.spatial_poses)
            .zip(reference.spatial_poses)
            .enumerate()
        {
            let w = match joint_weights.and_then(|w| w.get(j)) {
                Some(&f) if f != 1.0 => weight * f,
                _ => weight,
            };
            // A joint the layer does not weigh in on is left as it is, matrix and all.
            if w != 0.0 {
                *t = additive(t, l, r, w, rotations.joint(j));
            }
        }
    }
}

/// The masked (partial) blend: `target = lerp(target, layer, w_j)` with one weight per
/// joint; a joint weighted 0 keeps the target's pose exactly, one weighted 1 takes the
/// layer's exactly (the upper body from one clip, the legs from another).
#[derive(Debug)]
pub struct MaskJob<'a> {
    /// The pose blended in.
    pub layer: HierarchicalPose<'a>,
    /// One weight per joint, each `0..=1`.
    pub joint_weights: &'a [f32],
    /// How rotations blend.
    pub rotations: Rotations<'a>,
    /// The pose in, the blend out.
    pub target: &'a mut [SpatialPose],
}

impl<'a> MaskJob<'a> {
    /// Checks the joint counts and the weights.
    pub fn validate(self) -> Result<Ready<Self>, BlendError> {
        let n = self.target.len();
        same_length("layer", self.layer.len(), n)?;
        same_length("joint weights", self.joint_weights.len(), n)?;
        self.rotations.check(n)?;
        weights_in("a joint weight", self.joint_weights, 0.0..=1.0)?;
        Ok(Ready(self))
    }
}

impl Ready<MaskJob<'_>> {
    /// Runs the job.
    pub fn run(self) {
        let MaskJob {
            layer,
            joint_weights,
            rotations,
            target,
        } = self.0;
        for (j, ((t, l), &w)) in target
            .iter_mut()
            .zip(layer.spatial_poses)
            .zip(joint_weights)
            .enumerate()
        {
            // A joint outside the mask is left as it is, matrix and all.
            if w > 0.0 {
                *t = lerp(t, l, curve::unit(w), rotations.joint(j));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(r: Vec3, s: Vec3, t: Vec3) -> SpatialPose {
        SpatialPose::new(r, s, t)
    }

    #[test]
    fn invert_undoes_concat() {
        let p = pose([10.0, -20.0, 30.0], [2.0, 0.5, 4.0], [1.0, 2.0, -3.0]);
        let back = concat(&p, &invert(&p));
        assert_eq!(back, SpatialPose::IDENTITY);
    }

    #[test]
    fn jobs_refuse_bad_inputs() {
        let a = [SpatialPose::IDENTITY; 3];
        let mut t = [SpatialPose::IDENTITY; 2];
        let err = CopyJob {
            source: HierarchicalPose::new(&a),
            target: &mut t,
        }
        .validate()
        .unwrap_err();
        assert_eq!(
            err,
            BlendError::Length {
                input: "source",
                expected: 2,
                found: 3
            }
        );
        let b = [SpatialPose::IDENTITY; 2];
        let err = LerpJob {
            to: HierarchicalPose::new(&b),
            u: f32::NAN,
            rotations: Rotations::ANGLES,
            target: &mut t,
        }
        .validate()
        .unwrap_err();
        assert!(matches!(err, BlendError::Weight { input: "u", .. }));
        let err = MaskJob {
            layer: HierarchicalPose::new(&b),
            joint_weights: &[0.5, 1.5],
            rotations: Rotations::ANGLES,
            target: &mut t,
        }
        .validate()
        .unwrap_err();
        assert!(matches!(err, BlendError::Weight { .. }));
        let err = WeightedBlendJob {
            layers: &[],
            rest: HierarchicalPose::new(&b),
            threshold: 0.1,
            rotations: Rotations::ANGLES,
            target: &mut t,
        }
        .validate()
        .unwrap_err();
        assert_eq!(err, BlendError::NoLayers);
        // Quaternion rotations need every joint's channels.
        let err = LerpJob {
            to: HierarchicalPose::new(&b),
            u: 0.5,
            rotations: Rotations {
                blend: RotationBlend::Quaternion,
                order: EulerOrder::Xyz,
                channels: &[Channels::ROTATE_XYZ],
            },
            target: &mut t,
        }
        .validate()
        .unwrap_err();
        assert!(matches!(
            err,
            BlendError::Length {
                input: "channels",
                ..
            }
        ));
    }

    #[test]
    fn weighted_blend_normalises_and_falls_back_to_rest() {
        let a = [pose([10.0, 0.0, 0.0], [1.0; 3], [2.0, 0.0, 0.0])];
        let b = [pose([30.0, 0.0, 0.0], [3.0; 3], [4.0, 0.0, 0.0])];
        let rest = [SpatialPose::IDENTITY];
        let mut t = [SpatialPose::IDENTITY];
        let layers = [
            WeightedPose {
                pose: HierarchicalPose::new(&a),
                weight: 1.0,
                joint_weights: None,
            },
            WeightedPose {
                pose: HierarchicalPose::new(&b),
                weight: 3.0,
                joint_weights: None,
            },
        ];
        WeightedBlendJob {
            layers: &layers,
            rest: HierarchicalPose::new(&rest),
            threshold: 0.1,
            rotations: Rotations::ANGLES,
            target: &mut t,
        }
        .validate()
        .unwrap()
        .run();
        assert_eq!(t[0].rotation_deg, [25.0, 0.0, 0.0]);
        assert_eq!(t[0].scale, [2.5; 3]);
        assert_eq!(t[0].translation, [3.5, 0.0, 0.0]);
        // A total weight of 0.25 under a threshold of 1: the rest pose weighs 0.75.
        let light = [WeightedPose {
            pose: HierarchicalPose::new(&b),
            weight: 0.25,
            joint_weights: None,
        }];
        WeightedBlendJob {
            layers: &light,
            rest: HierarchicalPose::new(&rest),
            threshold: 1.0,
            rotations: Rotations::ANGLES,
            target: &mut t,
        }
        .validate()
        .unwrap()
        .run();
        assert_eq!(t[0].rotation_deg, [7.5, 0.0, 0.0]);
        assert_eq!(t[0].scale, [1.5; 3]);
    }
}
