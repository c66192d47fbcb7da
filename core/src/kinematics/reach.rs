//! Reaching a point in task space: the channel values along the chain from a root joint to
//! an effector joint that put the effector's object-space position on a target, optionally
//! with the wrist's pitch (the approach angle) given too. No allocation, fixed capacity (`L`
//! nodes on the chain), bounded work, and an answer for every target: an unreachable one
//! gives the closest pose the solver found and how far it still is, never NaN.
//!
//! # The job
//! As core's other jobs: explicit inputs, checked once, then a run that cannot fail.
//! - [`ReachChain::new`] takes the pose pool (topology, channels, Euler order, base pose),
//!   the root and effector joints, and the limits of the channels ([`ChannelLimit`], from a
//!   servo map with [`servo_limits`] or written out), and checks them.
//! - [`ReachTarget::new`] checks the target (finite, within [`MAX_COORDINATE`]) and
//!   [`ReachTarget::with_pitch`] the pitch (within ±90 degrees).
//! - [`ReachChain::solve`] starts from a hierarchy state (its local pose gives the start
//!   values and every value the solver does not move; its object pose the frame of the root's
//!   parent) and returns a [`Reach`]: the solved values, the position reached, the distance
//!   left and the pitch error.
//!
//! The solved values are the chain's rotation (and translation) channels, root included, the
//! effector's own excluded: rotating the effector about itself does not move its position, so
//! its channels (the OpenManipulator-X's gripper) keep their start values. Every value stays
//! within its limits, and a channel with no limit is free, or held with [`Unlisted::Held`].
//!
//! # Pitch
//! The pitch is the angle of the effector's last link (from its parent joint to it) below
//! object space's horizontal plane, z up: 0 points level, +90 straight down, -90 straight
//! up, as a positive `rotate_y` tips the OpenManipulator-X's hand down. With a pitch, the
//! solver minimises `|Δp|² + (ℓ Δs)²`, ℓ the chain's length and `s` the sine of the pitch, so
//! that the pitch counts about as much as the position where both cannot be met.
//!
//! # The method, and why
//! Two methods, chosen by the chain's shape, with the first's answers checked by the same
//! forward kinematics as the second's:
//! - **Analytic**, for a yaw joint followed by three pitch joints about one axis, every link
//!   in the plane of the yaw (the OpenManipulator-X, and any arm of that shape): the yaw is
//!   `atan2` of the target, and with the pitch given the wrist point is fixed, which leaves
//!   a two-link planar solve (law of cosines). Eight branches (yaw forwards or backwards over
//!   the top, the hand pointing out or in, elbow up or down) are tried; the best within the
//!   limits wins, the one closest to the start on a tie.
//! - **Damped least squares** (Levenberg-Marquardt) for every other chain, for a position
//!   without a pitch (a redundant problem: the smallest move from the start is the natural
//!   answer), and to polish an analytic answer the limits spoiled:
//!   `Δθ = Jᵀ (J Jᵀ + λ² I)⁻¹ e` with J 3×n (4×n with a pitch), so a 3×3 or 4×4 Cholesky
//!   solve, whatever n. λ grows when a step fails and shrinks when one succeeds, which keeps
//!   steps bounded at singularities (the arm straight up, or stretched at the edge of its
//!   workspace). A value at a limit that the gradient pushes outwards is frozen and the step
//!   solved without it; one the gradient pulls inwards stays free, which is how the
//!   iteration leaves a corner of the limits. On the analytic shape, the iteration starts
//!   with the yaw already facing the target, as every answer does.
//! - When the iteration stalls short of the target (a limit in the way), it starts again
//!   from other poses: on the analytic shape, the planar solutions for a fan of wrist
//!   pitches, those in limits nearest the start first; on any chain, the middle of the
//!   limits and poses spread within them. The best answer of all is returned.
//!
//! The evidence: the OpenManipulator-X, 1,000 targets made by forward kinematics from random
//! joint angles within the limits, every solve started from the base pose, success judged by
//! an independent `f64` model of the arm at 0.1 mm (`core/tests/reach.rs`; the bench's
//! `reach` workloads run the same set, beside `k`'s `JacobianIkSolver`):
//!
//! | method | position | position and pitch |
//! |---|---|---|
//! | damped least squares from the start alone | 97.5 % | 83.3 % |
//! | the same with restarts ([`Strategy::Iterative`]) | 100 %, 11.6 passes | 97.0 %, 27.7 passes |
//! | [`Strategy::Auto`]: yaw facing, then DLS; with a pitch the closed form | 100 %, 6.4 passes | 100 %, 1 pass |
//! | k 0.32, 100 iterations, `f32` | 87.6 % | – |
//!
//! Per solve on x86-64 (`bench/report.sh`'s reach section): a position 2.3 µs and about
//! 26,000 instructions, a position with a pitch 0.9 µs and 8,900; k 56 µs and 584,000. On
//! the firmware's Cortex-M4F (QEMU, `firmware_budget`): 75,600 and 24,800 instructions,
//! libm's `sincosf` (double precision in software there) most of them. FABRIK and CCD were not
//! taken: both move points, not angles, so the single-axis hinges and limits of a servo arm
//! need a projection after every move, and CCD curls the chain and converges slowly near the
//! target (Buss 2004); the closed form where the shape allows and DLS elsewhere cover every
//! chain in fewer passes.
//!
//! # Bounds
//! One solve runs at most [`MAX_EVALUATIONS`] forward kinematics passes, whatever the target,
//! and the analytic solve a fixed number of branches. Every intermediate is checked for
//! finiteness where a division or a square root could make it otherwise.

use crate::hierarchy::NodeIndex;
use crate::math::{Mat4, Vec3};
use crate::pool::HierarchicalPosePool;
use crate::pose::{Channels, EulerOrder, SpatialPose};
use crate::servo::{ServoMap, ServoSpec};
use crate::state::HierarchyState;
use core::fmt;

mod dls;
mod planar;

/// The largest coordinate a target may have, in the rig's length unit: far beyond any rig,
/// and small enough that squared distances stay finite in `f32`.
pub const MAX_COORDINATE: f32 = 1.0e6;

/// The most forward-kinematics passes one solve makes, over all its starts.
pub const MAX_EVALUATIONS: u16 = 256;

/// Value slots of a chain node: rotation about x, y, z (degrees), translation along x, y, z.
const SLOTS: usize = 6;

/// Degrees to radians.
const DEG: f32 = core::f32::consts::PI / 180.0;

/// The solver stops when the cost is below `(TOLERANCE · ℓ)²`, ℓ the chain's length: about
/// 1 µm on the OpenManipulator-X, well above `f32` forward kinematics' rounding.
const TOLERANCE: f32 = 2.0e-6;

/// A limit on one channel of one joint: the channel's value (the local rotation in degrees,
/// or translation) stays within `min..=max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelLimit {
    /// The joint.
    pub node: NodeIndex,
    /// One rotation or translation channel (`Channels::ROTATE_Y`, ...).
    pub channel: Channels,
    /// Lowest value.
    pub min: f32,
    /// Highest value.
    pub max: f32,
}

impl ChannelLimit {
    /// The joint limits of one servo: its joint, its rotation channel, its limits in degrees.
    pub fn from_servo(spec: &ServoSpec) -> ChannelLimit {
        ChannelLimit {
            node: spec.joint(),
            channel: Channels::rotate_axis(spec.axis().index()),
            min: spec.min_deg(),
            max: spec.max_deg(),
        }
    }
}

/// The limits of every servo of a map, for [`ReachChain::new`].
pub fn servo_limits<const S: usize>(
    servos: &ServoMap<S>,
) -> impl Iterator<Item = ChannelLimit> + '_ {
    servos.iter().map(ChannelLimit::from_servo)
}

/// What the solver does with a rotation or translation channel of the chain that no limit
/// names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Unlisted {
    /// Solve it, without limits.
    #[default]
    Free,
    /// Keep its start value: on a servo rig, only the channels that servos drive can move
    /// the real arm.
    Held,
}

/// Why a chain or a target was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ReachError {
    /// A node index beyond the hierarchy.
    NodeOutOfRange {
        /// The index.
        node: NodeIndex,
    },
    /// The root is not an ancestor of the effector (or is the effector).
    NotAnAncestor {
        /// The root asked for.
        root: NodeIndex,
        /// The effector.
        effector: NodeIndex,
    },
    /// The chain from the root to the effector has more nodes than the capacity `L`.
    ChainTooLong {
        /// The capacity.
        capacity: usize,
    },
    /// No channel on the chain can move the effector.
    NoDegreesOfFreedom,
    /// A limit that is not one rotation or translation channel, not finite, or whose
    /// minimum is above its maximum.
    BadLimit {
        /// The joint.
        node: NodeIndex,
        /// The channel given.
        channel: Channels,
    },
    /// A limit on a chain joint's channel that the joint does not animate.
    LimitOutsideChannels {
        /// The joint.
        node: NodeIndex,
        /// The channel given.
        channel: Channels,
    },
    /// Every link of the chain has zero length and nothing translates: the effector cannot
    /// move.
    ZeroLength,
    /// A target coordinate or the pitch is NaN or infinite.
    NotFinite,
    /// A target coordinate beyond ±[`MAX_COORDINATE`].
    TooFar,
    /// A pitch beyond ±90 degrees.
    PitchOutOfRange,
}

impl fmt::Display for ReachError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReachError::NodeOutOfRange { node } => write!(f, "node {node} does not exist"),
            ReachError::NotAnAncestor { root, effector } => write!(
                f,
                "node {root} is not an ancestor of the effector, node {effector}"
            ),
            ReachError::ChainTooLong { capacity } => {
                write!(f, "the chain has more than {capacity} nodes")
            }
            ReachError::NoDegreesOfFreedom => {
                f.write_str("no channel on the chain moves the effector")
            }
            ReachError::BadLimit { node, channel } => write!(
                f,
                "node {node}: the limit on {channel} is not one finite, ordered range of one \
                 rotation or translation channel"
            ),
            ReachError::LimitOutsideChannels { node, channel } => write!(
                f,
                "node {node}: a limit on {channel}, which the node does not animate"
            ),
            ReachError::ZeroLength => {
                f.write_str("every link of the chain has zero length: the effector cannot move")
            }
            ReachError::NotFinite => f.write_str("the target is not finite"),
            ReachError::TooFar => f.write_str("a target coordinate is beyond ±1e6"),
            ReachError::PitchOutOfRange => f.write_str("the pitch is beyond ±90 degrees"),
        }
    }
}

impl core::error::Error for ReachError {}

/// A checked target: an object-space position, and optionally the pitch of the wrist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachTarget {
    position: Vec3,
    pitch_deg: Option<f32>,
}

impl ReachTarget {
    /// A position to reach; refused when a coordinate is not finite or beyond
    /// ±[`MAX_COORDINATE`].
    pub fn new(position: Vec3) -> Result<ReachTarget, ReachError> {
        if !position.iter().all(|v| v.is_finite()) {
            return Err(ReachError::NotFinite);
        }
        if position.iter().any(|v| v.abs() > MAX_COORDINATE) {
            return Err(ReachError::TooFar);
        }
        Ok(ReachTarget {
            position,
            pitch_deg: None,
        })
    }

    /// The same target with the wrist's pitch given, in degrees below the horizontal (see the
    /// module documentation); refused beyond ±90 or when not finite.
    pub fn with_pitch(self, pitch_deg: f32) -> Result<ReachTarget, ReachError> {
        if !pitch_deg.is_finite() {
            return Err(ReachError::NotFinite);
        }
        if pitch_deg.abs() > 90.0 {
            return Err(ReachError::PitchOutOfRange);
        }
        Ok(ReachTarget {
            pitch_deg: Some(pitch_deg),
            ..self
        })
    }

    /// The position.
    pub const fn position(&self) -> Vec3 {
        self.position
    }

    /// The pitch, when given, in degrees.
    pub const fn pitch_deg(&self) -> Option<f32> {
        self.pitch_deg
    }
}

/// One node of the chain: which of its slots the solver moves, and their limits.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Link {
    node: NodeIndex,
    /// Bit `k` set: slot `k` is solved.
    dofs: u8,
    min: [f32; SLOTS],
    max: [f32; SLOTS],
}

impl Link {
    const EMPTY: Link = Link {
        node: NodeIndex(0),
        dofs: 0,
        min: [f32::NEG_INFINITY; SLOTS],
        max: [f32::INFINITY; SLOTS],
    };

    fn solves(&self, slot: usize) -> bool {
        self.dofs & (1 << slot) != 0
    }
}

/// The slot of a single rotation or translation channel.
fn slot_of(channel: Channels) -> Option<usize> {
    (0..3)
        .find(|&a| channel == Channels::rotate_axis(a))
        .or_else(|| {
            (0..3)
                .find(|&a| channel == Channels(0x100 << a))
                .map(|a| a + 3)
        })
}

/// The channel of a slot.
fn channel_of(slot: usize) -> Channels {
    if slot < 3 {
        Channels::rotate_axis(slot)
    } else {
        Channels(0x100 << (slot - 3))
    }
}

/// A checked chain from a root joint to an effector joint, at most `L` nodes, with the
/// channels the solver moves and their limits.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachChain<const L: usize> {
    links: [Link; L],
    len: usize,
    order: EulerOrder,
    /// The chain's length in the base pose (the sum of its links): the scale of tolerances,
    /// damping and the pitch's weight.
    length: f32,
}

impl<const L: usize> ReachChain<L> {
    /// The chain from `root` down to `effector` in `pool`'s hierarchy. `limits` may name
    /// joints off the chain (a whole servo map), which are ignored; a rotation or
    /// translation channel of a chain joint that no limit names is free or held, as
    /// `unlisted` says. Scale channels are never solved.
    pub fn new<const N: usize, const P: usize>(
        pool: &HierarchicalPosePool<'_, N, P>,
        root: NodeIndex,
        effector: NodeIndex,
        limits: impl IntoIterator<Item = ChannelLimit>,
        unlisted: Unlisted,
    ) -> Result<ReachChain<L>, ReachError> {
        let hierarchy = pool.hierarchy();
        let count = pool.node_count();
        for node in [root, effector] {
            if node.get() >= count {
                return Err(ReachError::NodeOutOfRange { node });
            }
        }
        if !hierarchy.is_ancestor(root, effector) {
            return Err(ReachError::NotAnAncestor { root, effector });
        }
        // The path, effector first, then reversed so that the root comes first.
        let mut links = [Link::EMPTY; L];
        let mut len = 0;
        let mut cur = Some(effector);
        while let Some(node) = cur {
            if len == L {
                return Err(ReachError::ChainTooLong { capacity: L });
            }
            links[len].node = node;
            len += 1;
            if node == root {
                break;
            }
            cur = hierarchy.parent_of(node);
        }
        links[..len].reverse();
        let order = pool.euler_order();

        // Every rotation and translation channel of the nodes above the effector is a
        // degree of freedom unless a limit pins it or `Held` keeps it.
        let mut listed = [0u8; L];
        for limit in limits {
            let Some(i) = links[..len].iter().position(|l| l.node == limit.node) else {
                continue;
            };
            let ok = limit.min.is_finite() && limit.max.is_finite() && limit.min <= limit.max;
            let slot = match slot_of(limit.channel) {
                Some(s) if ok => s,
                _ => {
                    return Err(ReachError::BadLimit {
                        node: limit.node,
                        channel: limit.channel,
                    })
                }
            };
            if !pool.channels(limit.node).contains(limit.channel) {
                return Err(ReachError::LimitOutsideChannels {
                    node: limit.node,
                    channel: limit.channel,
                });
            }
            let link = &mut links[i];
            // Two limits on one channel: both hold.
            link.min[slot] = link.min[slot].max(limit.min);
            link.max[slot] = link.max[slot].min(limit.max);
            if link.min[slot] > link.max[slot] {
                return Err(ReachError::BadLimit {
                    node: limit.node,
                    channel: limit.channel,
                });
            }
            listed[i] |= 1 << slot;
        }
        let mut any = false;
        let mut translates = false;
        for (link, listed) in links[..len - 1].iter_mut().zip(listed) {
            let channels = pool.channels(link.node);
            for slot in 0..SLOTS {
                let animated = channels.contains(channel_of(slot));
                if animated && (unlisted == Unlisted::Free || listed & (1 << slot) != 0) {
                    link.dofs |= 1 << slot;
                    any = true;
                    translates |= slot >= 3;
                }
            }
        }
        if !any {
            return Err(ReachError::NoDegreesOfFreedom);
        }
        let base = pool.base_pose().spatial_poses;
        let mut length = 0.0f32;
        for link in &links[1..len] {
            if let Some(p) = base.get(link.node.get()) {
                length += norm(p.translation);
            }
        }
        if !(length.is_finite() && length > 0.0) {
            if !translates {
                return Err(ReachError::ZeroLength);
            }
            // Translation alone moves the effector; a unit length keeps the scales sane.
            length = 1.0;
        }
        Ok(ReachChain {
            links,
            len,
            order,
            length,
        })
    }

    /// The nodes of the chain, root first, effector last.
    pub fn nodes(&self) -> impl Iterator<Item = NodeIndex> + '_ {
        self.links[..self.len].iter().map(|l| l.node)
    }

    /// The channels the solver moves, with their limits (±∞ for a free one): node, one
    /// channel, min, max.
    pub fn dofs(&self) -> impl Iterator<Item = (NodeIndex, Channels, f32, f32)> + '_ {
        self.links[..self.len].iter().flat_map(|l| {
            (0..SLOTS)
                .filter(move |&s| l.solves(s))
                .map(move |s| (l.node, channel_of(s), l.min[s], l.max[s]))
        })
    }

    /// The chain's length in the base pose (the sum of its links' translations).
    pub const fn length(&self) -> f32 {
        self.length
    }

    /// The values that put the effector on `target`, starting from `start`: a state of the
    /// pool's hierarchy whose local pose holds the start values (and everything the solver
    /// does not move) and whose object pose holds the root's parent's frame (both as
    /// [`HierarchyState::update`] leaves them). A node the state lacks reads as the
    /// identity pose. Never fails: an unreachable target gives the closest pose found.
    pub fn solve<const N: usize>(
        &self,
        start: &HierarchyState<'_, N>,
        target: &ReachTarget,
    ) -> Reach<L> {
        self.solve_with(start, target, Strategy::Auto)
    }

    /// [`ReachChain::solve`] with the methods `strategy` allows.
    pub fn solve_with<const N: usize>(
        &self,
        start: &HierarchyState<'_, N>,
        target: &ReachTarget,
        strategy: Strategy,
    ) -> Reach<L> {
        let mut work = Work::new(self, start, target);
        let start_q = work.start;
        let mut best = Candidate::NONE;
        let shape = match strategy {
            Strategy::Auto => planar::Planar::detect(self, &mut work, target.pitch_deg.is_some()),
            Strategy::Iterative => None,
        };
        // With a pitch and the analytic shape, the closed form first.
        if let (Some(shape), Some(_)) = (&shape, target.pitch_deg) {
            if let Some(q) = shape.with_pitch(self, &mut work, &start_q) {
                best.consider(&mut work, self, &q, ReachMethod::Analytic);
            }
        }
        // Damped least squares from the start: the smallest move for a redundant target.
        if !best.done(&work) {
            let from = match &shape {
                Some(shape) => shape.facing(self, &work, &start_q),
                None => start_q,
            };
            let (q, e) = dls::solve(self, &mut work, &from);
            best.keep(&q, e, ReachMethod::DampedLeastSquares);
        }
        if !best.done(&work) {
            // Stuck: other starts. The analytic shape gives exact seeds for a fan of pitches;
            // any chain has the middle of its limits and poses spread within them.
            // Seeds are made one at a time (the planar ones ranked first, as branches), so
            // that no array of whole poses sits on the stack.
            let ranked = shape
                .as_ref()
                .map(|s| s.seeds::<L, SEEDS>(self, &mut work, &start_q));
            let n = ranked.as_ref().map_or(SEEDS, |r| r.len());
            // A planar seed is already an answer: analytic when it meets the target.
            let seeded = if shape.is_some() {
                ReachMethod::Analytic
            } else {
                ReachMethod::Restarted
            };
            for k in 0..n {
                if best.done(&work) || work.evaluations >= MAX_EVALUATIONS {
                    break;
                }
                let seed = match (&shape, &ranked) {
                    (Some(shape), Some(ranked)) => ranked.values(shape, &start_q, k),
                    _ => spread_seed(self, &start_q, k),
                };
                best.consider(&mut work, self, &seed, seeded);
                if best.done(&work) {
                    break;
                }
                let (q, e) = dls::solve(self, &mut work, &seed);
                best.keep(&q, e, ReachMethod::Restarted);
            }
        }
        best.into_reach(self, &mut work)
    }
}

/// Which methods a solve may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Strategy {
    /// The closed form where the chain has its shape, damped least squares otherwise and for
    /// a position alone, and restarts when the iteration stalls.
    #[default]
    Auto,
    /// Damped least squares only, restarting from spread poses: the general method alone on
    /// any chain, to compare with the closed form.
    Iterative,
}

/// Starts tried after the iteration from the start stalls.
const SEEDS: usize = 8;

/// Seed `k` for a chain of any shape: the middle of the limits first, then poses spread
/// within them by a fixed low-discrepancy sequence (deterministic). A free value keeps its
/// start, or for a rotation turns round it.
fn spread_seed<const L: usize>(
    chain: &ReachChain<L>,
    start: &[[f32; SLOTS]; L],
    k: usize,
) -> [[f32; SLOTS]; L] {
    let mut seed = *start;
    let mut dof = 0u32;
    for (values, link) in seed.iter_mut().zip(&chain.links[..chain.len]) {
        for (slot, v) in values.iter_mut().enumerate() {
            if !link.solves(slot) {
                continue;
            }
            let (lo, hi) = (link.min[slot], link.max[slot]);
            dof += 1;
            let u = if k == 0 {
                0.5
            } else {
                // The fractional part of k·α_d, α_d irrational per value: a Kronecker
                // sequence, spread evenly in every dimension.
                let alpha = [0.618_034, 0.754_878, 0.569_840, 0.682_328][dof as usize % 4]
                    + 0.1 * (dof / 4) as f32;
                let x = k as f32 * alpha;
                x - libm::floorf(x)
            };
            if lo.is_finite() && hi.is_finite() {
                *v = lo + (hi - lo) * u;
            } else if slot < 3 {
                *v += (u - 0.5) * 360.0;
            }
        }
    }
    seed
}

/// How the returned values were found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReachMethod {
    /// The closed form for a yaw and three pitch joints.
    Analytic,
    /// Damped least squares from the start pose.
    DampedLeastSquares,
    /// Damped least squares from another start, after the first stalled.
    Restarted,
}

impl ReachMethod {
    /// A short name: "analytic", "dls", "restarted".
    pub const fn name(self) -> &'static str {
        match self {
            ReachMethod::Analytic => "analytic",
            ReachMethod::DampedLeastSquares => "dls",
            ReachMethod::Restarted => "restarted",
        }
    }
}

/// What a solve found: the values of the chain's solved channels, where the effector ends
/// up, and how far from the target.
#[derive(Clone, Debug, PartialEq)]
pub struct Reach<const L: usize> {
    /// The chain's nodes and which of their slots were solved (not the limits: a result is
    /// kept small, it may live on a microcontroller's stack).
    nodes: [NodeIndex; L],
    dofs: [u8; L],
    len: usize,
    values: [[f32; SLOTS]; L],
    position: Vec3,
    distance: f32,
    pitch_deg: f32,
    pitch_error_deg: f32,
    method: ReachMethod,
    evaluations: u16,
}

impl<const L: usize> Reach<L> {
    /// The solved channels: node, one channel, value (the local rotation in degrees, or the
    /// translation), every one within its limits.
    pub fn values(&self) -> impl Iterator<Item = (NodeIndex, Channels, f32)> + '_ {
        self.nodes[..self.len]
            .iter()
            .zip(&self.dofs)
            .zip(&self.values)
            .flat_map(|((&node, &dofs), v)| {
                (0..SLOTS)
                    .filter(move |&s| dofs & (1 << s) != 0)
                    .map(move |s| (node, channel_of(s), v[s]))
            })
    }

    /// Writes the solved values into a local-space pose (indexed by node; a node beyond it is
    /// skipped). The matrices are not rebuilt: convert after.
    pub fn apply(&self, local: &mut [SpatialPose]) {
        for (node, channel, value) in self.values() {
            let (Some(pose), Some(slot)) = (local.get_mut(node.get()), slot_of(channel)) else {
                continue;
            };
            if slot < 3 {
                pose.rotation_deg[slot] = value;
            } else {
                pose.translation[slot - 3] = value;
            }
        }
    }

    /// Where the effector is with these values (object space).
    pub const fn position(&self) -> Vec3 {
        self.position
    }

    /// The distance from there to the target.
    pub const fn distance(&self) -> f32 {
        self.distance
    }

    /// The pitch of the effector's last link with these values, degrees below the
    /// horizontal.
    pub const fn pitch_deg(&self) -> f32 {
        self.pitch_deg
    }

    /// How far the pitch is from the target's, degrees (0 when the target gave none).
    pub const fn pitch_error_deg(&self) -> f32 {
        self.pitch_error_deg
    }

    /// True when the position is within `tolerance` of the target and the pitch, if given,
    /// within `pitch_tolerance_deg`.
    pub fn reached(&self, tolerance: f32, pitch_tolerance_deg: f32) -> bool {
        self.distance <= tolerance && self.pitch_error_deg <= pitch_tolerance_deg
    }

    /// How the values were found.
    pub const fn method(&self) -> ReachMethod {
        self.method
    }

    /// Forward-kinematics passes the solve made (at most [`MAX_EVALUATIONS`]).
    pub const fn evaluations(&self) -> u16 {
        self.evaluations
    }
}

/// The best values so far, with their pass.
struct Candidate<const L: usize> {
    best: Option<([[f32; SLOTS]; L], Eval)>,
    method: ReachMethod,
}

impl<const L: usize> Candidate<L> {
    const NONE: Candidate<L> = Candidate {
        best: None,
        method: ReachMethod::DampedLeastSquares,
    };

    /// Evaluates `q` and keeps it when it beats the best.
    fn consider(
        &mut self,
        work: &mut Work<L>,
        chain: &ReachChain<L>,
        q: &[[f32; SLOTS]; L],
        method: ReachMethod,
    ) {
        let e = work.eval(chain, q);
        self.keep(q, e, method);
    }

    /// Keeps `q`, whose pass is `e`, when it beats the best.
    fn keep(&mut self, q: &[[f32; SLOTS]; L], e: Eval, method: ReachMethod) {
        if self.best.as_ref().is_none_or(|(_, b)| e.cost < b.cost) {
            self.best = Some((*q, e));
            self.method = method;
        }
    }

    fn done(&self, work: &Work<L>) -> bool {
        self.best
            .as_ref()
            .is_some_and(|(_, b)| b.cost <= work.tolerance2)
    }

    fn into_reach(self, chain: &ReachChain<L>, work: &mut Work<L>) -> Reach<L> {
        let (q, e) = match self.best {
            Some(b) => b,
            None => {
                let q = work.start;
                (q, work.eval(chain, &q))
            }
        };
        let pitch_error_deg = match work.goal.pitch_deg {
            Some(p) => (e.pitch_deg - p).abs(),
            None => 0.0,
        };
        Reach {
            nodes: chain.links.map(|l| l.node),
            dofs: chain.links.map(|l| l.dofs),
            len: chain.len,
            values: q,
            position: e.position,
            distance: e.distance,
            pitch_deg: e.pitch_deg,
            pitch_error_deg,
            method: self.method,
            evaluations: work.evaluations,
        }
    }
}

/// What a solve aims at.
#[derive(Clone, Copy, Debug)]
struct Goal {
    position: Vec3,
    pitch_deg: Option<f32>,
    /// The sine of the pitch, when given.
    pitch_sin: f32,
    /// The pitch's weight in the cost (the chain's length).
    weight: f32,
}

impl Goal {
    /// The cost of a squared distance and a pitch's sine: the distance, plus the pitch
    /// weighted when the goal has one. A non-finite cost (an overflow) is infinite, so it
    /// never wins.
    fn cost(&self, distance2: f32, pitch_sin: f32) -> f32 {
        let mut cost = distance2;
        if self.pitch_deg.is_some() {
            let e = self.weight * (self.pitch_sin - pitch_sin);
            cost += e * e;
        }
        if cost.is_finite() {
            cost
        } else {
            f32::INFINITY
        }
    }
}

/// The result of one forward-kinematics pass.
#[derive(Clone, Copy, Debug)]
struct Eval {
    position: Vec3,
    /// The effector's parent joint: the wrist, whose link to the effector has the pitch.
    wrist: Vec3,
    distance: f32,
    pitch_deg: f32,
    /// The sine of the pitch.
    pitch_sin: f32,
    cost: f32,
}

/// The solver's working state: the fixed frame above the root, the start values, the scales
/// it never changes, and the object matrices of the last pass.
#[derive(Clone, Copy, Debug)]
struct Work<const L: usize> {
    base: Mat4,
    start: [[f32; SLOTS]; L],
    scale: [Vec3; L],
    object: [Mat4; L],
    goal: Goal,
    tolerance2: f32,
    evaluations: u16,
}

impl<const L: usize> Work<L> {
    fn new<const N: usize>(
        chain: &ReachChain<L>,
        state: &HierarchyState<'_, N>,
        target: &ReachTarget,
    ) -> Work<L> {
        let hierarchy = state.hierarchy();
        let root = chain.links[0].node;
        let base = hierarchy
            .parent_of(root)
            .and_then(|p| state.object().get(p))
            .map_or(Mat4::IDENTITY, |p| p.transform);
        // A parent frame that is not finite would poison every pass: the identity instead.
        let base = if base.is_finite() {
            base
        } else {
            Mat4::IDENTITY
        };
        let mut start = [[0.0; SLOTS]; L];
        let mut scale = [[1.0; 3]; L];
        for (i, link) in chain.links[..chain.len].iter().enumerate() {
            let p = state
                .local()
                .get(link.node)
                .copied()
                .unwrap_or(SpatialPose::IDENTITY);
            let finite = |v: f32, default: f32| if v.is_finite() { v } else { default };
            for a in 0..3 {
                start[i][a] = finite(p.rotation_deg[a], 0.0);
                start[i][a + 3] = finite(p.translation[a], 0.0);
                scale[i][a] = finite(p.scale[a], 1.0);
            }
            // Start within the limits: every value the solver returns is.
            for (slot, v) in start[i].iter_mut().enumerate() {
                if link.solves(slot) {
                    *v = clamp(*v, link.min[slot], link.max[slot]);
                }
            }
        }
        let tolerance = TOLERANCE * chain.length;
        Work {
            base,
            start,
            scale,
            object: [Mat4::IDENTITY; L],
            goal: Goal {
                position: target.position,
                pitch_deg: target.pitch_deg,
                pitch_sin: libm::sinf(target.pitch_deg.unwrap_or(0.0) * DEG),
                weight: chain.length,
            },
            tolerance2: tolerance * tolerance,
            evaluations: 0,
        }
    }

    /// The parent frame of chain node `i` after the last pass.
    fn parent(&self, i: usize) -> &Mat4 {
        match i.checked_sub(1) {
            Some(p) => &self.object[p],
            None => &self.base,
        }
    }

    /// Forward kinematics along the chain for values `q`, and the cost against the goal.
    fn eval(&mut self, chain: &ReachChain<L>, q: &[[f32; SLOTS]; L]) -> Eval {
        self.evaluations = self.evaluations.saturating_add(1);
        let last = chain.len - 1;
        let mut m = self.base;
        for (i, (values, scale)) in q[..last].iter().zip(&self.scale).enumerate() {
            let mut local = SpatialPose::new(
                [values[0], values[1], values[2]],
                *scale,
                [values[3], values[4], values[5]],
            );
            local.convert(chain.order);
            m = m.mul_affine(&local.transform);
            self.object[i] = m;
        }
        let t = &q[last];
        let position = m.transform_point([t[3], t[4], t[5]]);
        let wrist = m.translation();
        self.score(position, wrist)
    }

    /// The cost of an effector position and wrist position.
    fn score(&self, position: Vec3, wrist: Vec3) -> Eval {
        let d = sub(self.goal.position, position);
        let d2 = dot(d, d);
        let pitch_sin = pitch_sin(sub(position, wrist));
        let cost = self.goal.cost(d2, pitch_sin);
        Eval {
            position,
            wrist,
            distance: libm::sqrtf(d2),
            pitch_deg: libm::asinf(pitch_sin.clamp(-1.0, 1.0)) / DEG,
            pitch_sin,
            cost,
        }
    }
}

/// The sine of the pitch of a link `a` (down positive); 0 for a link of no length.
fn pitch_sin(a: Vec3) -> f32 {
    let n = norm(a);
    if n > f32::MIN_POSITIVE && n.is_finite() {
        (-a[2] / n).clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

/// `v` within `lo..=hi` (which may be infinite); NaN counts as 0. Unlike `f32::clamp` it has
/// no panic path, whose message would link float formatting into firmware.
fn clamp(v: f32, lo: f32, hi: f32) -> f32 {
    let v = if v.is_nan() { 0.0 } else { v };
    v.max(lo).min(hi)
}

fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: Vec3, b: Vec3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: Vec3) -> f32 {
    libm::sqrtf(dot(a, a))
}

/// Column `c` of a matrix's linear part.
fn column(m: &Mat4, c: usize) -> Vec3 {
    [m.m[c * 4], m.m[c * 4 + 1], m.m[c * 4 + 2]]
}

/// `m`'s linear part times `v`.
fn linear(m: &Mat4, v: Vec3) -> Vec3 {
    let mut out = [0.0; 3];
    for (r, o) in out.iter_mut().enumerate() {
        *o = m.get(r, 0) * v[0] + m.get(r, 1) * v[1] + m.get(r, 2) * v[2];
    }
    out
}

#[cfg(test)]
mod tests;
