//! Unit tests of spatial poses: channel names, concatenation and interpolation, masks, the
//! rotation matrix against the product of its axis rotations, and restoring a pose from a
//! matrix.

use super::*;

#[test]
fn channel_names_and_display() {
    assert_eq!(
        Channels::from_name("rotate_xyz"),
        Some(Channels::ROTATE_XYZ)
    );
    assert_eq!(
        Channels::from_name("translate_yz"),
        Some(Channels::TRANSLATE_YZ)
    );
    assert_eq!(Channels::from_name("bogus"), None);
    let c = Channels::ROTATE_XYZ.union(Channels::TRANSLATE_YZ);
    let mut words = heapless::String::<64>::new();
    core::fmt::Write::write_fmt(&mut words, format_args!("{c}")).unwrap();
    assert_eq!(words, "rotate xyz + translate yz");
    let mut words = heapless::String::<64>::new();
    core::fmt::Write::write_fmt(&mut words, format_args!("{}", Channels::NONE)).unwrap();
    assert_eq!(words, "none");
}

#[test]
fn concat_deconcat_and_lerp() {
    let a = SpatialPose::new([10.0, 20.0, 30.0], [2.0, 1.0, 0.5], [1.0, 2.0, 3.0]);
    let b = SpatialPose::new([1.0, -2.0, 3.0], [1.5, 2.0, 4.0], [-1.0, 0.5, 0.0]);
    let c = a.concat(&b);
    assert_eq!(c.rotation_deg, [11.0, 18.0, 33.0]);
    assert_eq!(c.scale, [3.0, 2.0, 2.0]);
    assert_eq!(c.translation, [0.0, 2.5, 3.0]);
    assert_eq!(c.deconcat(&a), b);
    let m = a.lerp(&b, 0.5);
    assert_eq!(m.rotation_deg, [5.5, 9.0, 16.5]);
    assert_eq!(
        a.lerp(&b, 0.0),
        SpatialPose {
            transform: Mat4::IDENTITY,
            ..a
        }
    );
}

#[test]
fn masked_keeps_only_channels() {
    let p = SpatialPose::new([1.0, 2.0, 3.0], [2.0, 2.0, 2.0], [4.0, 5.0, 6.0]);
    let m = p.masked(Channels::ROTATE_Z.union(Channels::TRANSLATE_YZ));
    assert_eq!(m.rotation_deg, [0.0, 0.0, 3.0]);
    assert_eq!(m.scale, [1.0; 3]);
    assert_eq!(m.translation, [0.0, 5.0, 6.0]);
}

// Rotation matrix (3x3, row-major) about one axis, from the angle's sine and cosine.
fn axis_rotation(axis: usize, s: f32, c: f32) -> [[f32; 3]; 3] {
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

// The rotation as first written: a full 3x3 product per non-zero axis. The faster
// form must give the same values (a zero's sign may differ). Both take their sines and
// cosines from `trig`, which its own tests check against libm's double precision: this
// checks the products.
fn rotation_by_products(rotation_deg: Vec3, order: EulerOrder) -> [[f32; 3]; 3] {
    let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for axis in order.axes() {
        if rotation_deg[axis] == 0.0 {
            continue;
        }
        let (s, c) = crate::trig::sin_cos_deg(rotation_deg[axis]);
        let m = axis_rotation(axis, s, c);
        let mut out = [[0.0f32; 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = r[i][0] * m[0][j] + r[i][1] * m[1][j] + r[i][2] * m[2][j];
            }
        }
        r = out;
    }
    r
}

#[test]
fn rotation_matrix_equals_the_product_of_axis_rotations() {
    let mut seed = 0x1234_5678_u32;
    let mut next = || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        // One angle in four is zero, so every combination of skipped axes comes up.
        if seed >> 30 == 0 {
            0.0
        } else {
            ((seed >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0) * 400.0
        }
    };
    for _ in 0..3000 {
        let angles = [next(), next(), next()];
        for order in EulerOrder::ALL {
            assert_eq!(
                rotation_matrix(angles, order),
                rotation_by_products(angles, order),
                "{angles:?} {order}"
            );
        }
    }
}

#[test]
fn convert_is_trs() {
    let mut p = SpatialPose::new([0.0, 0.0, 90.0], [2.0, 3.0, 4.0], [1.0, 2.0, 3.0]);
    p.convert(EulerOrder::Xyz);
    let x = p.transform.transform_point([1.0, 0.0, 0.0]);
    // Scale x by 2, rotate +90 about z (x -> y), then translate.
    assert!((x[0] - 1.0).abs() < 1e-6 && (x[1] - 4.0).abs() < 1e-6 && (x[2] - 3.0).abs() < 1e-6);
}

#[test]
fn restore_rejects_bad_matrices() {
    let mut m = Mat4::IDENTITY;
    m.m[0] = f32::NAN;
    assert_eq!(
        SpatialPose::restore(&m, EulerOrder::Xyz),
        Err(RestoreError::NotFinite)
    );
    let mut m = Mat4::IDENTITY;
    m.m[5] = 0.0;
    assert_eq!(
        SpatialPose::restore(&m, EulerOrder::Xyz),
        Err(RestoreError::ZeroScale)
    );
}

#[test]
fn restore_mirrored_matrix() {
    let mut p = SpatialPose::new([10.0, 20.0, 30.0], [-2.0, 1.0, 1.0], [0.0; 3]);
    p.convert(EulerOrder::Zyx);
    let mut q = SpatialPose::restore(&p.transform, EulerOrder::Zyx).unwrap();
    q.convert(EulerOrder::Zyx);
    assert!(q.transform.max_abs_diff(&p.transform) < 1e-5);
}
