//! Quaternion slerp of multi-axis joints against an independent reference written here in
//! f64: Euler angles to a quaternion as the product of axis quaternions, the textbook slerp
//! (`sin((1 − u)θ) a + sin(uθ) b` over `sin θ`, on the shorter arc) and its rotation matrix.
//! Checked through the whole pipeline: the state's lerp and smoothstep of a joint that
//! turns about three axes, back to Euler angles and through convert, against the reference
//! matrix; and `Quat::slerp` on its own.

use armature_core::hierarchy::{Hierarchy, NodeSpec};
use armature_core::pool::{HierarchicalPosePool, KeyPoseEntry, PoseIndex};
use armature_core::pose::{Channels, EulerOrder, SpatialPose};
use armature_core::quat::Quat;
use armature_core::state::{HierarchyState, Interpolation, RotationBlend};
use proptest::prelude::*;

type Q = [f64; 4]; // w, x, y, z

fn axis_quat(axis: usize, deg: f64) -> Q {
    let half = deg.to_radians() / 2.0;
    let mut q = [half.cos(), 0.0, 0.0, 0.0];
    q[1 + axis] = half.sin();
    q
}

fn mul(a: Q, b: Q) -> Q {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

fn euler(angles: [f64; 3], order: EulerOrder) -> Q {
    order.axes().iter().fold([1.0, 0.0, 0.0, 0.0], |q, &a| {
        mul(q, axis_quat(a, angles[a]))
    })
}

fn slerp(a: Q, mut b: Q, u: f64) -> Q {
    let mut dot: f64 = (0..4).map(|i| a[i] * b[i]).sum();
    if dot < 0.0 {
        b = b.map(|x| -x);
        dot = -dot;
    }
    if dot > 1.0 - 1e-12 {
        return a;
    }
    let theta = dot.min(1.0).acos();
    let (wa, wb) = (
        ((1.0 - u) * theta).sin() / theta.sin(),
        (u * theta).sin() / theta.sin(),
    );
    [0, 1, 2, 3].map(|i| wa * a[i] + wb * b[i])
}

fn matrix(q: Q) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

fn widen(v: [f32; 3]) -> [f64; 3] {
    v.map(f64::from)
}

static BALL: Hierarchy<1> = match Hierarchy::from_specs(&[NodeSpec::root("ball")]) {
    Ok(h) => h,
    Err(_) => panic!("bad hierarchy"),
};

fn angles() -> impl Strategy<Value = [f32; 3]> {
    [-170.0f32..170.0, -170.0f32..170.0, -170.0f32..170.0]
}

fn deltas() -> impl Strategy<Value = [f32; 3]> {
    [-80.0f32..80.0, -80.0f32..80.0, -80.0f32..80.0]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn lerp_and_smoothstep_of_a_ball_joint_follow_the_reference_slerp(
        order in 0usize..6,
        base in angles(),
        a in deltas(),
        b in deltas(),
        u in 0.0f32..1.0,
    ) {
        let order = EulerOrder::ALL[order];
        let keys = [
            [KeyPoseEntry { node: 0, pose: SpatialPose::rotation(a) }],
            [KeyPoseEntry { node: 0, pose: SpatialPose::rotation(b) }],
        ];
        let pool = HierarchicalPosePool::<1, 3>::from_tables(
            &BALL,
            order,
            &[Channels::ROTATE_XYZ],
            &[SpatialPose::rotation(base)],
            &[&keys[0], &keys[1]],
        )
        .unwrap();
        let full = |d: [f32; 3]| {
            let (base, d) = (widen(base), widen(d));
            [base[0] + d[0], base[1] + d[1], base[2] + d[2]]
        };
        let (qa, qb) = (euler(full(a), order), euler(full(b), order));
        let uf = f64::from(u);
        let eased = uf * uf * (3.0 - 2.0 * uf);
        for (how, at) in [
            (Interpolation::Lerp { from: PoseIndex(1), to: PoseIndex(2), u }, uf),
            (Interpolation::Smoothstep { from: PoseIndex(1), to: PoseIndex(2), u }, eased),
        ] {
            let want = matrix(slerp(qa, qb, at));
            let mut state = HierarchyState::new(&BALL).with_rotation_blend(RotationBlend::Quaternion);
            state.update(&pool, how).unwrap();
            let m = state.local().spatial_poses[0].transform;
            for (i, row) in want.iter().enumerate() {
                for (j, w) in row.iter().enumerate() {
                    let got = f64::from(m.get(i, j));
                    prop_assert!((got - w).abs() < 2e-4, "{how:?}: [{i}][{j}] {got} vs {w}");
                }
            }
        }
    }

    #[test]
    fn quat_slerp_follows_the_reference(
        a in angles(),
        b in angles(),
        u in 0.0f32..1.0,
    ) {
        let order = EulerOrder::Xyz;
        let got = Quat::from_euler(a, order).slerp(Quat::from_euler(b, order), u).to_matrix();
        let want = matrix(slerp(euler(widen(a), order), euler(widen(b), order), f64::from(u)));
        for (g, w) in got.iter().flatten().zip(want.iter().flatten()) {
            prop_assert!((f64::from(*g) - w).abs() < 1e-5);
        }
    }
}

#[test]
fn the_euler_blend_bends_where_slerp_does_not() {
    // Two rotations 90 degrees apart on two axes at once: halfway, the angle-by-angle blend
    // is off the great circle, the quaternion blend on it.
    let keys = [
        [KeyPoseEntry {
            node: 0,
            pose: SpatialPose::rotation([90.0, 0.0, 0.0]),
        }],
        [KeyPoseEntry {
            node: 0,
            pose: SpatialPose::rotation([0.0, 0.0, 90.0]),
        }],
    ];
    let pool = HierarchicalPosePool::<1, 3>::from_tables(
        &BALL,
        EulerOrder::Xyz,
        &[Channels::ROTATE_XYZ],
        &[SpatialPose::IDENTITY],
        &[&keys[0], &keys[1]],
    )
    .unwrap();
    let half = Interpolation::Lerp {
        from: PoseIndex(1),
        to: PoseIndex(2),
        u: 0.5,
    };
    let want = matrix(slerp(
        euler([90.0, 0.0, 0.0], EulerOrder::Xyz),
        euler([0.0, 0.0, 90.0], EulerOrder::Xyz),
        0.5,
    ));
    let off = |blend| {
        let mut state = HierarchyState::new(&BALL).with_rotation_blend(blend);
        state.update(&pool, half).unwrap();
        let m = state.local().spatial_poses[0].transform;
        let mut worst = 0.0f64;
        for (i, row) in want.iter().enumerate() {
            for (j, w) in row.iter().enumerate() {
                worst = worst.max((f64::from(m.get(i, j)) - w).abs());
            }
        }
        worst
    };
    assert!(off(RotationBlend::Quaternion) < 1e-5);
    assert!(off(RotationBlend::EulerAngles) > 0.1);
}
