//! Forward and inverse kinematics, convert and restore, checked against hand-computed
//! matrices and against naive reference implementations written here.

use armature_core::hierarchy::{Hierarchy, NodeIndex, NodeSpec};
use armature_core::math::Mat4;
use armature_core::pool::{HierarchicalPosePool, KeyPoseEntry, PoseIndex};
use armature_core::pose::{Channels, EulerOrder, SpatialPose};
use armature_core::state::{HierarchyState, Interpolation};
use proptest::prelude::*;

type Rows = [[f32; 3]; 3];

/// Rotation matrices for Euler angles (90, 90, 90) degrees, multiplied out by hand from
/// Rx(90) = [1 0 0; 0 0 -1; 0 1 0], Ry(90) = [0 0 1; 0 1 0; -1 0 0], Rz(90) = [0 -1 0; 1 0 0; 0 0 1].
const R90: [(EulerOrder, Rows); 6] = [
    (EulerOrder::Xyz, [[0., 0., 1.], [0., -1., 0.], [1., 0., 0.]]),
    (EulerOrder::Yzx, [[0., 1., 0.], [1., 0., 0.], [0., 0., -1.]]),
    (EulerOrder::Zxy, [[-1., 0., 0.], [0., 0., 1.], [0., 1., 0.]]),
    (EulerOrder::Yxz, [[1., 0., 0.], [0., 0., -1.], [0., 1., 0.]]),
    (EulerOrder::Xzy, [[0., -1., 0.], [1., 0., 0.], [0., 0., 1.]]),
    (EulerOrder::Zyx, [[0., 0., 1.], [0., 1., 0.], [-1., 0., 0.]]),
];

/// Object-space positions of joints j1, j2, j3 of the chain in `hand_computed_chain_fk`, per
/// order: j1 = t0 + col0(R), j2 = j1 + 2 col1(R), j3 = j2 + 2 col1(R).
const POSITIONS: [[[f32; 3]; 3]; 6] = [
    [[1., 2., 4.], [1., 0., 4.], [1., -2., 4.]],
    [[1., 3., 3.], [3., 3., 3.], [5., 3., 3.]],
    [[0., 2., 3.], [0., 2., 5.], [0., 2., 7.]],
    [[2., 2., 3.], [2., 2., 5.], [2., 2., 7.]],
    [[1., 3., 3.], [-1., 3., 3.], [-3., 3., 3.]],
    [[1., 2., 2.], [1., 4., 2.], [1., 6., 2.]],
];

#[test]
fn hand_computed_chain_fk() {
    let h = Hierarchy::<4>::from_specs(&[
        NodeSpec::root("root"),
        NodeSpec::child("j1", 0),
        NodeSpec::child("j2", 1),
        NodeSpec::child("j3", 2),
    ])
    .unwrap();
    for ((order, r), positions) in R90.iter().zip(POSITIONS.iter()) {
        let pool = HierarchicalPosePool::<4, 1>::from_tables(
            &h,
            *order,
            &[Channels::NONE; 4],
            &[
                SpatialPose::new([90.0; 3], [1.0; 3], [1.0, 2.0, 3.0]),
                SpatialPose::translation([1.0, 0.0, 0.0]),
                SpatialPose::new([0.0, 0.0, 90.0], [2.0; 3], [0.0, 2.0, 0.0]),
                SpatialPose::translation([1.0, 0.0, 0.0]),
            ],
            &[],
        )
        .unwrap();
        let mut s = HierarchyState::new(&h);
        s.update(&pool, Interpolation::Step(PoseIndex::BASE))
            .unwrap();
        let root = s.object().spatial_poses[0].transform;
        let expected_root = Mat4::from_cols(
            [r[0][0], r[1][0], r[2][0], 0.0],
            [r[0][1], r[1][1], r[2][1], 0.0],
            [r[0][2], r[1][2], r[2][2], 0.0],
            [1.0, 2.0, 3.0, 1.0],
        );
        assert!(
            root.max_abs_diff(&expected_root) < 1e-6,
            "{order}: {root:?}"
        );
        for (j, p) in positions.iter().enumerate() {
            let got = s.object_position(NodeIndex(j as u16 + 1)).unwrap();
            for a in 0..3 {
                assert!(
                    (got[a] - p[a]).abs() < 1e-5,
                    "{order} j{}: {got:?} != {p:?}",
                    j + 1
                );
            }
        }
        // j2's object matrix: R · Rz(90) · 2, i.e. columns 2·col1(R), -2·col0(R), 2·col2(R).
        let j2 = s.object().spatial_poses[2].transform;
        let col = |c: usize, k: f32| [k * r[0][c], k * r[1][c], k * r[2][c], 0.0];
        let p = positions[1];
        let expected_j2 = Mat4::from_cols(
            col(1, 2.0),
            col(0, -2.0),
            col(2, 2.0),
            [p[0], p[1], p[2], 1.0],
        );
        assert!(j2.max_abs_diff(&expected_j2) < 1e-5, "{order}: {j2:?}");
    }
}

/// A naive column-major 4x4 product, written independently of the crate's.
fn naive_mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [0.0f32; 16];
    for r in 0..4 {
        for c in 0..4 {
            m[c * 4 + r] = (0..4).map(|k| a.m[k * 4 + r] * b.m[c * 4 + k]).sum();
        }
    }
    Mat4 { m }
}

/// Object matrix by recursion up the parent chain, the textbook definition of FK.
fn naive_object(parents: &[Option<u16>], local: &[SpatialPose], i: usize) -> Mat4 {
    match parents[i] {
        None => local[i].transform,
        Some(p) => naive_mul(
            &naive_object(parents, local, p as usize),
            &local[i].transform,
        ),
    }
}

fn angle() -> impl Strategy<Value = f32> {
    -179.0f32..179.0
}

fn pose_strategy() -> impl Strategy<Value = SpatialPose> {
    (
        (angle(), -85.0f32..85.0, angle()).prop_map(|(a, b, c)| [a, b, c]),
        [0.25f32..4.0, 0.25f32..4.0, 0.25f32..4.0],
        [-5.0f32..5.0, -5.0f32..5.0, -5.0f32..5.0],
    )
        .prop_map(|(r, s, t)| SpatialPose::new(r, s, t))
}

fn order_strategy() -> impl Strategy<Value = EulerOrder> {
    prop::sample::select(EulerOrder::ALL.to_vec())
}

/// A random tree of 1..=16 nodes: each node's parent is any earlier node, or none.
fn tree_strategy() -> impl Strategy<Value = Vec<(Option<u16>, SpatialPose)>> {
    (1usize..=16).prop_flat_map(|n| {
        (0..n)
            .map(|i| {
                let parent = if i == 0 {
                    Just(None).boxed()
                } else {
                    prop_oneof![1 => Just(None), 6 => (0..i as u16).prop_map(Some)].boxed()
                };
                (parent, pose_strategy())
            })
            .collect::<Vec<_>>()
    })
}

fn build(tree: &[(Option<u16>, SpatialPose)]) -> Hierarchy<16> {
    let names: Vec<String> = (0..tree.len()).map(|i| format!("n{i}")).collect();
    let specs: Vec<NodeSpec<'_>> = names
        .iter()
        .zip(tree)
        .map(|(name, (parent, _))| NodeSpec {
            name,
            parent: *parent,
        })
        .collect();
    Hierarchy::from_specs(&specs).unwrap()
}

/// The product, over node `i`'s ancestors, of each one's largest scale over its smallest:
/// how much undoing their matrices can magnify a rounding error (1 for uniform scales).
fn conditioning(tree: &[(Option<u16>, SpatialPose)], i: usize) -> f32 {
    let mut k = 1.0f32;
    let mut at = tree[i].0;
    while let Some(p) = at {
        let s = tree[p as usize].1.scale.map(f32::abs);
        k *= s.iter().cloned().fold(0.0, f32::max) / s.iter().cloned().fold(f32::MAX, f32::min);
        at = tree[p as usize].0;
    }
    k
}

fn rel_close(a: &Mat4, b: &Mat4) -> bool {
    let scale = b.m.iter().fold(1.0f32, |acc, v| acc.max(v.abs()));
    a.max_abs_diff(b) <= 1e-5 * scale
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// FK over any tree equals the recursive definition (relative tolerance 1e-5).
    #[test]
    fn fk_matches_recursive_reference(tree in tree_strategy(), order in order_strategy()) {
        let h = build(&tree);
        let base: Vec<SpatialPose> = tree.iter().map(|(_, p)| *p).collect();
        let pool = HierarchicalPosePool::<16, 1>::from_tables(&h, order, &vec![Channels::NONE; tree.len()], &base, &[]).unwrap();
        let mut s = HierarchyState::new(&h);
        s.update(&pool, Interpolation::Step(PoseIndex::BASE)).unwrap();
        let parents: Vec<Option<u16>> = tree.iter().map(|(p, _)| *p).collect();
        for i in 0..tree.len() {
            let expected = naive_object(&parents, s.local().spatial_poses, i);
            prop_assert!(rel_close(&s.object().spatial_poses[i].transform, &expected), "node {}", i);
        }
    }

    /// IK undoes FK: the local matrices come back (relative tolerance 1e-4), and so do their
    /// descriptions (angles within 0.05 degrees, scales and translations within 1e-3).
    #[test]
    fn ik_of_fk_gives_back_local(tree in tree_strategy(), order in order_strategy()) {
        let h = build(&tree);
        let base: Vec<SpatialPose> = tree
            .iter()
            .map(|(_, p)| SpatialPose::new(arrange(p.rotation_deg, order), p.scale, p.translation))
            .collect();
        let pool = HierarchicalPosePool::<16, 1>::from_tables(&h, order, &vec![Channels::NONE; tree.len()], &base, &[]).unwrap();
        let mut s = HierarchyState::new(&h);
        s.update(&pool, Interpolation::Step(PoseIndex::BASE)).unwrap();
        let before: Vec<SpatialPose> = s.local().spatial_poses.to_vec();
        s.local_mut().reset();
        s.inverse_kinematics(order).unwrap();
        for (i, (got, want)) in s.local().spatial_poses.iter().zip(&before).enumerate() {
            let scale = want.transform.m.iter().fold(1.0f32, |acc, v| acc.max(v.abs()));
            // Undoing the parents' matrices loses f32 precision in proportion to how far
            // from uniform their scales are: the tolerances grow with that conditioning.
            let k = conditioning(&tree, i);
            prop_assert!(got.transform.max_abs_diff(&want.transform) <= 1e-4 * scale * k, "node {} k {}", i, k);
            for a in 0..3 {
                prop_assert!((got.rotation_deg[a] - want.rotation_deg[a]).abs() < 0.05 * k, "node {} rot {:?} {:?} k {}", i, got.rotation_deg, want.rotation_deg, k);
                prop_assert!((got.scale[a] - want.scale[a]).abs() < 1e-3 * k * want.scale[a].abs().max(1.0));
                prop_assert!((got.translation[a] - want.translation[a]).abs() < 1e-3 * scale * k);
            }
        }
    }

    /// restore(convert(p)) == p with the middle angle within ±85 degrees: angles within
    /// 0.01 degrees, scales within 1e-5 relative, translations exact.
    #[test]
    fn restore_of_convert_gives_back_pose(p in pose_strategy(), order in order_strategy()) {
        let mut pose = SpatialPose::new(arrange(p.rotation_deg, order), p.scale, p.translation);
        pose.convert(order);
        let back = SpatialPose::restore(&pose.transform, order).unwrap();
        for a in 0..3 {
            prop_assert!((back.rotation_deg[a] - pose.rotation_deg[a]).abs() < 0.01, "{:?} vs {:?}", back.rotation_deg, pose.rotation_deg);
            prop_assert!((back.scale[a] - pose.scale[a]).abs() <= 1e-5 * pose.scale[a]);
            prop_assert_eq!(back.translation[a], pose.translation[a]);
        }
    }

    /// convert(restore(M)) == M for matrices whose middle angle is within 1e-3 degrees of
    /// ±90 (gimbal lock and its neighbourhood): elements within 1e-5 after unit scale.
    #[test]
    fn convert_of_restore_near_gimbal_lock(
        outer in [angle(), angle()],
        offset in prop_oneof![Just(0.0f32), -1e-3f32..1e-3],
        sign in prop_oneof![Just(1.0f32), Just(-1.0f32)],
        order in order_strategy(),
    ) {
        let [i, j, k] = order.axes();
        let mut r = [0.0f32; 3];
        r[i] = outer[0];
        r[j] = sign * 90.0 + offset;
        r[k] = outer[1];
        let mut pose = SpatialPose::rotation(r);
        pose.convert(order);
        let mut back = SpatialPose::restore(&pose.transform, order).unwrap();
        back.convert(order);
        prop_assert!(back.transform.max_abs_diff(&pose.transform) < 1e-5, "{:?} -> {:?}", r, back.rotation_deg);
    }

    /// deconcat(concat(a, b), a) == b (rotations and translations within 1e-4, scales 1e-5
    /// relative).
    #[test]
    fn deconcat_undoes_concat(a in pose_strategy(), b in pose_strategy()) {
        let back = a.concat(&b).deconcat(&a);
        for x in 0..3 {
            prop_assert!((back.rotation_deg[x] - b.rotation_deg[x]).abs() < 1e-4);
            prop_assert!((back.scale[x] - b.scale[x]).abs() <= 1e-5 * b.scale[x]);
            prop_assert!((back.translation[x] - b.translation[x]).abs() < 1e-4);
        }
    }

    /// Skipping the components a node does not animate changes nothing: the update equals
    /// the full computation done by hand with the spatial pose operations.
    #[test]
    fn channel_skipping_equals_full_computation(
        base in prop::collection::vec(pose_strategy(), 4),
        delta in prop::collection::vec(pose_strategy(), 4),
        delta2 in prop::collection::vec(pose_strategy(), 4),
        bits in prop::collection::vec(0u16..0x800, 4),
        u in 0.0f32..1.0,
    ) {
        let h = Hierarchy::<4>::from_specs(&[
            NodeSpec::root("a"), NodeSpec::child("b", 0), NodeSpec::child("c", 1), NodeSpec::child("d", 0),
        ]).unwrap();
        let channels: Vec<Channels> = bits.iter().map(|b| Channels(b & 0x777)).collect();
        let keys: Vec<KeyPoseEntry> = (0..4).map(|n| KeyPoseEntry { node: n as u16, pose: delta[n].masked(channels[n]) }).collect();
        let keys2: Vec<KeyPoseEntry> = (0..4).map(|n| KeyPoseEntry { node: n as u16, pose: delta2[n].masked(channels[n]) }).collect();
        let pool = HierarchicalPosePool::<4, 3>::from_tables(&h, EulerOrder::Zyx, &channels, &base, &[&keys, &keys2]).unwrap();
        let mut s = HierarchyState::new(&h);
        s.update(&pool, Interpolation::Lerp { from: PoseIndex(1), to: PoseIndex(2), u }).unwrap();
        let mut parent_obj: Vec<Mat4> = Vec::new();
        for n in 0..4 {
            let sample = keys[n].pose.lerp(&keys2[n].pose, u);
            let mut local = base[n].concat(&sample);
            local.convert(EulerOrder::Zyx);
            let obj = match h.parent_of(NodeIndex(n as u16)) {
                None => local.transform,
                Some(p) => naive_mul(&parent_obj[p.get()], &local.transform),
            };
            prop_assert!(rel_close(&s.object().spatial_poses[n].transform, &obj));
            parent_obj.push(obj);
        }
    }
}

/// Places the generated angles so that the one meant to stay within ±85 degrees (index 1
/// of the strategy) lands on the order's middle axis.
fn arrange(generated: [f32; 3], order: EulerOrder) -> [f32; 3] {
    let [i, j, k] = order.axes();
    let mut r = [0.0f32; 3];
    r[i] = generated[0];
    r[j] = generated[1];
    r[k] = generated[2];
    r
}

/// FK over one subtree updates that subtree (to what full FK gives) and leaves every other
/// node's object matrix as it was.
#[test]
fn subtree_fk_touches_only_the_subtree() {
    use armature_core::rigs::humanoid;
    let h = &humanoid::HIERARCHY;
    let mut full = HierarchyState::new(h);
    full.update(&humanoid::POOL, Interpolation::Step(PoseIndex(1)))
        .unwrap();
    // Start from the base pose everywhere, then change the locals to key pose 1's and run FK
    // on the right arm only.
    let mut s = HierarchyState::new(h);
    s.update(&humanoid::POOL, Interpolation::Step(PoseIndex::BASE))
        .unwrap();
    let before: Vec<Mat4> = s
        .object()
        .spatial_poses
        .iter()
        .map(|p| p.transform)
        .collect();
    s.interpolate(&humanoid::POOL, Interpolation::Step(PoseIndex(1)))
        .unwrap();
    s.concat(&humanoid::POOL).unwrap();
    s.convert(humanoid::EULER_ORDER);
    let shoulder = h.index_of("shoulder_r").unwrap();
    s.forward_kinematics_subtree(shoulder);
    for (i, earlier) in before.iter().enumerate() {
        let node = NodeIndex(i as u16);
        let in_subtree = node == shoulder || h.is_ancestor(shoulder, node);
        let got = s.object().spatial_poses[i].transform;
        let want = if in_subtree {
            full.object().spatial_poses[i].transform
        } else {
            *earlier
        };
        assert_eq!(got, want, "node {i} ({})", h.node(node).unwrap().name);
    }
    // The left arm moved in key pose 1 too, but was not recomputed.
    let hand_l = h.index_of("hand_l").unwrap().get();
    assert_ne!(
        s.object().spatial_poses[hand_l].transform,
        full.object().spatial_poses[hand_l].transform
    );
}
