//! One solve from start to answer: the order in which the methods are tried (the closed
//! form, damped least squares from the start, then restarts), the best answer kept across
//! them, and the working state every method shares: the goal, the forward-kinematics pass
//! and its cost. [`dls`](super::dls) and [`planar`](super::planar) are the methods; this is
//! what runs them and judges their answers by one measure.

use super::chain::ReachChain;
use super::outcome::{Reach, ReachMethod};
use super::target::ReachTarget;
use super::vector::{clamp, dot, norm, sub};
use super::{dls, planar, DEG, MAX_EVALUATIONS, SLOTS, TOLERANCE};
use crate::math::{Mat4, Vec3};
use crate::pose::SpatialPose;
use crate::state::HierarchyState;

impl<const L: usize> ReachChain<L> {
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
            Strategy::Auto => planar::Planar::detect(self, &mut work, target.pitch_deg().is_some()),
            Strategy::Iterative => None,
        };
        // With a pitch and the analytic shape, the closed form first.
        if let (Some(shape), Some(_)) = (&shape, target.pitch_deg()) {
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
pub(super) struct Goal {
    pub(super) position: Vec3,
    pub(super) pitch_deg: Option<f32>,
    /// The sine of the pitch, when given.
    pub(super) pitch_sin: f32,
    /// The pitch's weight in the cost (the chain's length).
    pub(super) weight: f32,
}

impl Goal {
    /// The cost of a squared distance and a pitch's sine: the distance, plus the pitch
    /// weighted when the goal has one. A non-finite cost (an overflow) is infinite, so it
    /// never wins.
    pub(super) fn cost(&self, distance2: f32, pitch_sin: f32) -> f32 {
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
pub(super) struct Eval {
    pub(super) position: Vec3,
    /// The effector's parent joint: the wrist, whose link to the effector has the pitch.
    pub(super) wrist: Vec3,
    pub(super) distance: f32,
    pub(super) pitch_deg: f32,
    /// The sine of the pitch.
    pub(super) pitch_sin: f32,
    pub(super) cost: f32,
}

/// The solver's working state: the fixed frame above the root, the start values, the scales
/// it never changes, and the object matrices of the last pass.
#[derive(Clone, Copy, Debug)]
pub(super) struct Work<const L: usize> {
    pub(super) base: Mat4,
    pub(super) start: [[f32; SLOTS]; L],
    pub(super) scale: [Vec3; L],
    pub(super) object: [Mat4; L],
    pub(super) goal: Goal,
    pub(super) tolerance2: f32,
    pub(super) evaluations: u16,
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
                position: target.position(),
                pitch_deg: target.pitch_deg(),
                pitch_sin: crate::trig::sin_cos_deg(target.pitch_deg().unwrap_or(0.0)).0,
                weight: chain.length,
            },
            tolerance2: tolerance * tolerance,
            evaluations: 0,
        }
    }

    /// The parent frame of chain node `i` after the last pass.
    pub(super) fn parent(&self, i: usize) -> &Mat4 {
        match i.checked_sub(1) {
            Some(p) => &self.object[p],
            None => &self.base,
        }
    }

    /// Forward kinematics along the chain for values `q`, and the cost against the goal.
    pub(super) fn eval(&mut self, chain: &ReachChain<L>, q: &[[f32; SLOTS]; L]) -> Eval {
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
