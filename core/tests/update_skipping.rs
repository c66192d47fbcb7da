//! `HierarchyState::update` skips the nodes whose local description did not change since
//! its last update. These tests prove the skipping is never stale: after any sequence of
//! updates (repeated frames, changed frames, every interpolation, both rotation blends) and
//! of writes that bypass update (the `_mut` views, the phases alone, IK), every update gives
//! the same bits as a full recompute, the four phases run one by one on a fresh state, which
//! skips nothing.

use armature_core::hierarchy::{Hierarchy, NodeIndex, NodeSpec};
use armature_core::pool::{HierarchicalPosePool, KeyPoseEntry, PoseIndex};
use armature_core::pose::{Channels, EulerOrder, SpatialPose};
use armature_core::rigs::{humanoid as hum, openmanipulator_x as omx};
use armature_core::state::{HierarchyState, Interpolation, RotationBlend};
use proptest::prelude::*;

/// Most nodes a generated tree has.
const NODES: usize = 12;
/// Key poses a generated pool has (pose 0, the base pose, comes on top).
const KEYS: usize = 3;

/// What a test does to the state between checks.
#[derive(Clone, Debug)]
enum Op {
    /// An update, checked against the full recompute.
    Update(Interpolation),
    /// The last update again, checked (the case skipping is for).
    Again,
    /// An update of the second pool (the same hierarchy in another Euler order), checked.
    Other(Interpolation),
    /// A local matrix replaced, its description kept: only the matrix is stale.
    WriteLocalMatrix(usize, SpatialPose),
    /// A write through `local_mut`.
    WriteLocal(usize, SpatialPose),
    /// A write through `object_mut`.
    WriteObject(usize, SpatialPose),
    /// A write through `sample_mut`.
    WriteSample(usize, SpatialPose),
    /// Phase 1 alone.
    Interpolate(Interpolation),
    /// Phase 2 alone.
    Concat,
    /// Phase 3 alone, in any order (the pool's or another).
    Convert(EulerOrder),
    /// Phase 4 alone.
    Fk,
    /// Phase 4 for one subtree.
    FkSubtree(usize),
    /// Inverse kinematics in any order.
    Ik(EulerOrder),
    /// The rotation blend switched.
    Blend(RotationBlend),
}

/// Values that come out the same bits often (so that nodes hold still between frames),
/// signed zeros (whose sign a matrix keeps), and anything else.
fn value(range: f32) -> impl Strategy<Value = f32> {
    prop_oneof![
        2 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => Just(range / 2.0),
        4 => -range..range,
    ]
}

fn pose() -> impl Strategy<Value = SpatialPose> {
    (
        [value(179.0), value(85.0), value(179.0)],
        prop_oneof![
            2 => Just([1.0f32; 3]),
            1 => [0.25f32..4.0, 0.25f32..4.0, 0.25f32..4.0],
        ],
        [value(5.0), value(5.0), value(5.0)],
    )
        .prop_map(|(r, s, t)| SpatialPose::new(r, s, t))
}

fn order() -> impl Strategy<Value = EulerOrder> {
    prop::sample::select(EulerOrder::ALL.to_vec())
}

fn channels() -> impl Strategy<Value = Channels> {
    prop::sample::select(vec![
        Channels::NONE,
        Channels::ROTATE_Z,
        Channels::ROTATE_Y,
        Channels::ROTATE_XYZ,
        Channels::SCALE_XYZ,
        Channels::TRANSLATE_X,
        Channels(0x777),
    ])
}

/// A blend parameter: the ends, the middle, outside `0..=1` (clamped), anything.
fn u() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(0.0f32),
        Just(1.0f32),
        Just(0.5f32),
        -0.5f32..1.5,
        0.0f32..1.0,
    ]
}

/// Any interpolation of poses `0..poses` (pose 0 is the base pose).
fn interpolation(poses: u16) -> impl Strategy<Value = Interpolation> {
    let key = move || (0..poses).prop_map(PoseIndex);
    prop_oneof![
        key().prop_map(Interpolation::Step),
        (key(), key(), u()).prop_map(|(from, to, u)| Interpolation::Lerp { from, to, u }),
        (key(), key(), u()).prop_map(|(from, to, u)| Interpolation::Smoothstep { from, to, u }),
        (
            [key(), key(), key(), key()],
            [0.1f32..2.0, 0.1f32..2.0, 0.1f32..2.0],
            u()
        )
            .prop_map(|(poses, durations_s, u)| Interpolation::Cubic {
                poses,
                durations_s,
                u
            }),
    ]
}

/// Updates most of all (repeated ones often), then every other kind of write.
fn op(nodes: usize, poses: u16) -> impl Strategy<Value = Op> {
    prop_oneof![
        6 => interpolation(poses).prop_map(Op::Update),
        4 => Just(Op::Again),
        2 => interpolation(poses).prop_map(Op::Other),
        1 => (0..nodes, pose()).prop_map(|(i, p)| Op::WriteLocalMatrix(i, p)),
        1 => (0..nodes, pose()).prop_map(|(i, p)| Op::WriteLocal(i, p)),
        1 => (0..nodes, pose()).prop_map(|(i, p)| Op::WriteObject(i, p)),
        1 => (0..nodes, pose()).prop_map(|(i, p)| Op::WriteSample(i, p)),
        1 => interpolation(poses).prop_map(Op::Interpolate),
        1 => Just(Op::Concat),
        1 => order().prop_map(Op::Convert),
        1 => Just(Op::Fk),
        1 => (0..nodes).prop_map(Op::FkSubtree),
        1 => order().prop_map(Op::Ik),
        1 => prop::sample::select(vec![RotationBlend::EulerAngles, RotationBlend::Quaternion])
            .prop_map(Op::Blend),
    ]
}

/// A generated rig: parents (each an earlier node, or none), channels and base pose per
/// node, and per key pose the (node, delta) pairs it moves.
#[derive(Clone, Debug)]
struct Rig {
    parents: Vec<Option<u16>>,
    channels: Vec<Channels>,
    base: Vec<SpatialPose>,
    keys: Vec<Vec<KeyPoseEntry>>,
    order: EulerOrder,
}

fn rig() -> impl Strategy<Value = Rig> {
    (1usize..=NODES).prop_flat_map(|n| {
        let parents = (0..n)
            .map(|i| {
                if i == 0 {
                    Just(None).boxed()
                } else {
                    prop_oneof![1 => Just(None), 6 => (0..i as u16).prop_map(Some)].boxed()
                }
            })
            .collect::<Vec<_>>();
        let key = prop::collection::vec(
            (0..n as u16, pose()).prop_map(|(node, pose)| KeyPoseEntry { node, pose }),
            0..=n,
        );
        (
            parents,
            prop::collection::vec(channels(), n),
            prop::collection::vec(pose(), n),
            prop::collection::vec(key, KEYS),
            order(),
        )
            .prop_map(|(parents, channels, base, mut keys, order)| {
                // One entry per node and key pose (a pool takes no duplicates), moving only
                // what the node's channels animate (a pool takes nothing else).
                for k in &mut keys {
                    k.sort_by_key(|e| e.node);
                    k.dedup_by_key(|e| e.node);
                    for e in k.iter_mut() {
                        e.pose = e.pose.masked(channels[usize::from(e.node)]);
                    }
                }
                Rig {
                    parents,
                    channels,
                    base,
                    keys,
                    order,
                }
            })
    })
}

/// The full recompute: a fresh state with the same rotation blend, the four phases one by
/// one (none of them skips anything).
fn recompute<'h, const N: usize, const P: usize>(
    hierarchy: &'h Hierarchy<N>,
    pool: &HierarchicalPosePool<'_, N, P>,
    rotations: RotationBlend,
    how: Interpolation,
) -> HierarchyState<'h, N> {
    let mut s = HierarchyState::new(hierarchy).with_rotation_blend(rotations);
    s.interpolate(pool, how).unwrap();
    s.concat(pool).unwrap();
    s.convert(pool.euler_order());
    s.forward_kinematics();
    s
}

/// The bits of everything the four phases write: sample and local poses whole, the object
/// matrices (FK writes no object descriptions).
fn bits<const N: usize>(s: &HierarchyState<'_, N>) -> Vec<u32> {
    let pose = |p: &SpatialPose| {
        let mut v: Vec<u32> = p.transform.m.iter().map(|x| x.to_bits()).collect();
        for a in 0..3 {
            v.push(p.rotation_deg[a].to_bits());
            v.push(p.scale[a].to_bits());
            v.push(p.translation[a].to_bits());
        }
        v
    };
    let mut out = Vec::new();
    for p in s.sample().spatial_poses {
        out.extend(pose(p));
    }
    for p in s.local().spatial_poses {
        out.extend(pose(p));
    }
    for p in s.object().spatial_poses {
        out.extend(p.transform.m.iter().map(|x| x.to_bits()));
    }
    out
}

/// Runs `ops` on a state of `pool` (and of `other`, for [`Op::Other`]), checking every
/// update against the recompute; returns how many updates it checked.
fn run<const N: usize, const P: usize>(
    hierarchy: &Hierarchy<N>,
    pool: &HierarchicalPosePool<'_, N, P>,
    other: &HierarchicalPosePool<'_, N, P>,
    ops: &[Op],
) -> Result<usize, TestCaseError> {
    let mut s = HierarchyState::new(hierarchy);
    let mut last = (pool, Interpolation::Step(PoseIndex::BASE));
    let mut checked = 0;
    let n = hierarchy.count();
    for (step, op) in ops.iter().enumerate() {
        let how = match op {
            Op::Update(how) => Some((pool, *how)),
            Op::Again => Some(last),
            Op::Other(how) => Some((other, *how)),
            Op::WriteLocalMatrix(i, p) => {
                if let Some(slot) = s.local_mut().spatial_poses.get_mut(i % n) {
                    let mut m = *p;
                    m.convert(EulerOrder::Xyz);
                    slot.transform = m.transform;
                }
                None
            }
            Op::WriteLocal(i, p) => {
                if let Some(slot) = s.local_mut().spatial_poses.get_mut(i % n) {
                    *slot = *p;
                }
                None
            }
            Op::WriteObject(i, p) => {
                if let Some(slot) = s.object_mut().spatial_poses.get_mut(i % n) {
                    *slot = *p;
                }
                None
            }
            Op::WriteSample(i, p) => {
                if let Some(slot) = s.sample_mut().spatial_poses.get_mut(i % n) {
                    *slot = *p;
                }
                None
            }
            Op::Interpolate(how) => {
                s.interpolate(pool, *how).unwrap();
                None
            }
            Op::Concat => {
                s.concat(pool).unwrap();
                None
            }
            Op::Convert(order) => {
                s.convert(*order);
                None
            }
            Op::Fk => {
                s.forward_kinematics();
                None
            }
            Op::FkSubtree(i) => {
                s.forward_kinematics_subtree(NodeIndex((i % n) as u16));
                None
            }
            Op::Ik(order) => {
                // A singular matrix (a zero scale written above) is an error, not a panic;
                // either way the next update must rebuild what IK touched.
                let _ = s.inverse_kinematics(*order);
                None
            }
            Op::Blend(b) => {
                s.set_rotation_blend(*b);
                None
            }
        };
        if let Some((pool, how)) = how {
            last = (pool, how);
            s.update(pool, how).unwrap();
            let want = recompute(hierarchy, pool, s.rotation_blend(), how);
            prop_assert!(
                bits(&s) == bits(&want),
                "step {} ({:?}) differs from the recompute",
                step,
                op
            );
            checked += 1;
        }
    }
    Ok(checked)
}

fn ops(nodes: usize, poses: u16) -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec(op(nodes, poses), 1..40)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Generated trees, channels, base and key poses, and any sequence of operations.
    #[test]
    fn generated_rigs_update_as_the_recompute(
        (rig, ops) in rig().prop_flat_map(|r| {
            let n = r.parents.len();
            (Just(r), ops(n, KEYS as u16 + 1))
        })
    ) {
        let names: Vec<String> = (0..rig.parents.len()).map(|i| format!("n{i}")).collect();
        let specs: Vec<NodeSpec<'_>> = names
            .iter()
            .zip(&rig.parents)
            .map(|(name, parent)| NodeSpec { name, parent: *parent })
            .collect();
        let h = Hierarchy::<NODES>::from_specs(&specs).unwrap();
        let keys: Vec<&[KeyPoseEntry]> = rig.keys.iter().map(Vec::as_slice).collect();
        let pool = HierarchicalPosePool::<NODES, { KEYS + 1 }>::from_tables(
            &h, rig.order, &rig.channels, &rig.base, &keys,
        )
        .unwrap();
        let other_order = EulerOrder::ALL
            .into_iter()
            .find(|o| *o != rig.order)
            .unwrap();
        let other = HierarchicalPosePool::<NODES, { KEYS + 1 }>::from_tables(
            &h, other_order, &rig.channels, &rig.base, &keys,
        )
        .unwrap();
        run(&h, &pool, &other, &ops)?;
    }

    /// The built-in arm, with its own key poses.
    #[test]
    fn the_arm_updates_as_the_recompute(ops in ops(omx::NODE_COUNT, omx::POSE_COUNT as u16)) {
        run(&omx::HIERARCHY, &omx::POOL, &omx::POOL, &ops)?;
    }

    /// The built-in humanoid, with its own key poses.
    #[test]
    fn the_humanoid_updates_as_the_recompute(ops in ops(hum::NODE_COUNT, hum::POSE_COUNT as u16)) {
        run(&hum::HIERARCHY, &hum::POOL, &hum::POOL, &ops)?;
    }
}

/// The benchmark's moving workload, frame by frame: every frame of a lerp sweep and of a
/// step that alternates, each checked, so that the frames the benchmark times are right.
#[test]
fn moving_frames_update_as_the_recompute() {
    let mut s = HierarchyState::new(&omx::HIERARCHY);
    for frame in 0..256u32 {
        let how = if frame % 3 == 0 {
            Interpolation::Step(PoseIndex(1 + (frame / 3 % 2) as u16))
        } else {
            Interpolation::Lerp {
                from: PoseIndex(1),
                to: PoseIndex(2),
                u: (frame % 64) as f32 / 63.0,
            }
        };
        s.update(&omx::POOL, how).unwrap();
        let want = recompute(&omx::HIERARCHY, &omx::POOL, s.rotation_blend(), how);
        assert!(bits(&s) == bits(&want), "frame {frame}");
    }
}
