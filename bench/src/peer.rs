//! The peer: the `k` crate (openrr) computing the OpenManipulator-X chain that
//! `armature_core::rigs::openmanipulator_x` describes, so that one update of each can be
//! timed against the other for the same joint angles.
//!
//! k works in `f32` here, as armature-core does, so neither side pays for wider floats. Its
//! end effector is a fixed node where armature's rig has the gripper node (whose x rotation
//! turns the gripper about its own origin and so does not move the end-effector position).

use armature_core::state::HierarchyState;
use core::hint::black_box;
use k::nalgebra::{Translation3, Vector3};
use k::{connect, Chain, JointType, NodeBuilder};

/// Name of the fixed end-effector node.
pub const END_EFFECTOR: &str = "end_effector";

/// Number of k's movable joints (joint1..joint4).
pub const DOF: usize = 4;

/// The arm's chain in k: joint1 about z at (0.012, 0, 0); joint2 about y at (0, 0, 0.0595);
/// joint3 about y at (0.024, 0, 0.128); joint4 about y at (0.124, 0, 0); the end effector
/// fixed at (0.126, 0, 0). Each offset is relative to the previous joint.
pub fn openmanipulator_chain() -> Chain<f32> {
    openmanipulator_chain_limited([None, None, None, None])
}

/// [`openmanipulator_chain`] with joint limits (radians, joint1..joint4), which k's
/// `set_joint_positions` checks and its IK solver clamps to.
pub fn openmanipulator_chain_limited(limits: [Option<(f32, f32)>; DOF]) -> Chain<f32> {
    let revolute = |name: &str, axis, t: [f32; 3], limit: Option<(f32, f32)>| {
        NodeBuilder::new()
            .name(name)
            .translation(Translation3::new(t[0], t[1], t[2]))
            .joint_type(JointType::Rotational { axis })
            .limits(limit.map(|(lo, hi)| (lo..=hi).into()))
            .into_node()
    };
    let j1 = revolute("joint1", Vector3::z_axis(), [0.012, 0.0, 0.0], limits[0]);
    let j2 = revolute("joint2", Vector3::y_axis(), [0.0, 0.0, 0.0595], limits[1]);
    let j3 = revolute("joint3", Vector3::y_axis(), [0.024, 0.0, 0.128], limits[2]);
    let j4 = revolute("joint4", Vector3::y_axis(), [0.124, 0.0, 0.0], limits[3]);
    let ee = NodeBuilder::new()
        .name(END_EFFECTOR)
        .translation(Translation3::new(0.126, 0.0, 0.0))
        .joint_type(JointType::Fixed)
        .into_node();
    connect![j1 => j2 => j3 => j4 => ee];
    Chain::from_root(j1)
}

/// k's joint positions (radians) for an arm state's local pose: joint1's z angle, then the y
/// angles of joint2..joint4.
pub fn joint_positions(state: &HierarchyState<'_, 5>) -> [f32; DOF] {
    let local = state.local().spatial_poses;
    [
        local[0].rotation_deg[2].to_radians(),
        local[1].rotation_deg[1].to_radians(),
        local[2].rotation_deg[1].to_radians(),
        local[3].rotation_deg[1].to_radians(),
    ]
}

/// k's chain and the joint positions its update sets.
#[derive(Debug)]
pub struct Peer {
    chain: Chain<f32>,
    positions: [f32; DOF],
}

impl Peer {
    /// The chain, updated once at `positions`.
    pub fn new(positions: [f32; DOF]) -> Self {
        let mut peer = Peer {
            chain: openmanipulator_chain(),
            positions,
        };
        peer.update();
        peer
    }

    /// The peer with the joint angles of an arm state.
    pub fn matching(state: &HierarchyState<'_, 5>) -> Self {
        Self::new(joint_positions(state))
    }

    /// Number of nodes (the "per joint" divisor): four joints and the end effector.
    pub const fn joints(&self) -> usize {
        DOF + 1
    }

    /// k's update: set the joint positions (checked against limits, which are unset here),
    /// then recompute every world transform.
    ///
    /// # Panics
    ///
    /// When k refuses the positions (it cannot: the count matches and there are no limits).
    #[inline]
    pub fn update(&mut self) {
        self.chain
            .set_joint_positions(black_box(&self.positions))
            .expect("k takes four positions");
        black_box(self.chain.update_transforms());
    }

    /// The chain, for reading world transforms after [`Peer::update`].
    pub fn chain(&self) -> &Chain<f32> {
        &self.chain
    }

    /// The world position of the end effector after the last update.
    ///
    /// # Panics
    ///
    /// Never for a chain from [`openmanipulator_chain`] that has been updated.
    pub fn end_effector(&self) -> [f32; 3] {
        let t = self
            .chain
            .find(END_EFFECTOR)
            .and_then(|n| n.world_transform())
            .expect("the chain has an end effector and was updated");
        [t.translation.x, t.translation.y, t.translation.z]
    }
}
