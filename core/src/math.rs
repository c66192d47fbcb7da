//! The small amount of linear algebra the pipeline needs: 3-vectors and column-major 4x4
//! matrices in `f32` (the Cortex-M4F has a single-precision FPU), with the affine shortcuts
//! that forward kinematics and inverses can take because every pose matrix here is T·R·S.

/// Three components, in whatever unit the field that holds it names (degrees, metres, factor).
pub type Vec3 = [f32; 3];

/// A 4x4 matrix stored column-major: element (row r, column c) is `m[c * 4 + r]`.
///
/// Column-major matches the lab's framework and the `--json` output of the host, and puts a
/// transform's translation in `m[12..15]`.
///
/// With 4-float SIMD the matrix is 16-byte aligned, so that its columns load and store whole
/// (forward kinematics reads a parent's matrix right after storing it, and a column split
/// across cache lines slows that down; a pose is then 112 bytes, not 100). Without SIMD (a
/// Cortex-M4F) nothing loads more than one float, and RAM and flash keep the 100.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    any(
        target_feature = "sse2",
        target_feature = "neon",
        target_feature = "simd128"
    ),
    repr(C, align(16))
)]
pub struct Mat4 {
    /// The sixteen elements, column after column.
    pub m: [f32; 16],
}

impl Default for Mat4 {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Mat4 {
    /// The identity matrix.
    pub const IDENTITY: Mat4 = Mat4 {
        m: [
            1.0, 0.0, 0.0, 0.0, //
            0.0, 1.0, 0.0, 0.0, //
            0.0, 0.0, 1.0, 0.0, //
            0.0, 0.0, 0.0, 1.0,
        ],
    };

    /// Builds a matrix from its columns.
    pub const fn from_cols(c0: [f32; 4], c1: [f32; 4], c2: [f32; 4], c3: [f32; 4]) -> Mat4 {
        Mat4 {
            m: [
                c0[0], c0[1], c0[2], c0[3], c1[0], c1[1], c1[2], c1[3], c2[0], c2[1], c2[2], c2[3],
                c3[0], c3[1], c3[2], c3[3],
            ],
        }
    }

    /// Element at `row`, `col` (both 0..4).
    #[inline]
    pub const fn get(&self, row: usize, col: usize) -> f32 {
        self.m[col * 4 + row]
    }

    /// Sets the element at `row`, `col` (both 0..4).
    #[inline]
    pub fn set(&mut self, row: usize, col: usize, value: f32) {
        self.m[col * 4 + row] = value;
    }

    /// The translation part (fourth column, first three rows).
    #[inline]
    pub const fn translation(&self) -> Vec3 {
        [self.m[12], self.m[13], self.m[14]]
    }

    /// Full 4x4 product `self · rhs`.
    pub fn mul(&self, rhs: &Mat4) -> Mat4 {
        let mut out = [0.0f32; 16];
        for c in 0..4 {
            for r in 0..4 {
                let mut acc = 0.0f32;
                for k in 0..4 {
                    acc += self.m[k * 4 + r] * rhs.m[c * 4 + k];
                }
                out[c * 4 + r] = acc;
            }
        }
        Mat4 { m: out }
    }

    /// Product of two affine matrices (last row `0 0 0 1`), skipping the work the last row
    /// makes trivial: 36 multiplies instead of 64. For finite matrices the result's last row
    /// is exactly `0 0 0 1`.
    ///
    /// Forward kinematics is one of these per node, so its shape follows the target: with
    /// 4-float SIMD (SSE2, NEON, wasm simd128) each column is one vector expression over all
    /// four rows, the last row coming out `0 0 0 1` from `self`'s own; without (a Cortex-M4F)
    /// only the three rows that vary are computed. Both give the same bits, but for the sign
    /// of the last row's zeros: with four rows `0 · (negative)` leaves -0 there. Nothing reads
    /// those lanes, and making them +0 (adding +0 to each linear column) cost forward
    /// kinematics one dependent addition per product, a twelfth of the arm's FK time.
    #[inline(always)]
    pub fn mul_affine(&self, rhs: &Mat4) -> Mat4 {
        #[cfg(any(
            target_feature = "sse2",
            target_feature = "neon",
            target_feature = "simd128"
        ))]
        const ROWS: usize = 4;
        #[cfg(not(any(
            target_feature = "sse2",
            target_feature = "neon",
            target_feature = "simd128"
        )))]
        const ROWS: usize = 3;
        self.mul_affine_rows::<ROWS>(rhs)
    }

    /// [`Mat4::mul_affine`] computing the first `ROWS` rows (3 or 4) of each column; both
    /// forms are compiled on every target so that the tests check both.
    #[inline(always)]
    fn mul_affine_rows<const ROWS: usize>(&self, rhs: &Mat4) -> Mat4 {
        let a = &self.m;
        let b = &rhs.m;
        // With three rows the last row stays the identity's.
        let mut out = Mat4::IDENTITY.m;
        for c in 0..4 {
            let b0 = b[c * 4];
            let b1 = b[c * 4 + 1];
            let b2 = b[c * 4 + 2];
            for r in 0..ROWS {
                let sum = a[r] * b0 + a[4 + r] * b1 + a[8 + r] * b2;
                out[c * 4 + r] = if c == 3 { sum + a[12 + r] } else { sum };
            }
        }
        Mat4 { m: out }
    }

    /// Inverse of an affine matrix (last row `0 0 0 1`), through the adjugate of its 3x3 part,
    /// so it holds for any invertible linear part (non-uniform scale and the shear that FK
    /// through scaled parents produces). `None` when the 3x3 part is singular or not finite.
    pub fn inverse_affine(&self) -> Option<Mat4> {
        let a = self.get(0, 0);
        let b = self.get(0, 1);
        let c = self.get(0, 2);
        let d = self.get(1, 0);
        let e = self.get(1, 1);
        let f = self.get(1, 2);
        let g = self.get(2, 0);
        let h = self.get(2, 1);
        let i = self.get(2, 2);
        let co00 = e * i - f * h;
        let co01 = f * g - d * i;
        let co02 = d * h - e * g;
        let det = a * co00 + b * co01 + c * co02;
        if !det.is_finite() || det.abs() < f32::MIN_POSITIVE {
            return None;
        }
        let inv_det = 1.0 / det;
        // Inverse of the linear part: adjugate (transposed cofactors) over the determinant.
        let l = [
            [co00, c * h - b * i, b * f - c * e],
            [co01, a * i - c * g, c * d - a * f],
            [co02, b * g - a * h, a * e - b * d],
        ];
        let t = self.translation();
        let mut out = Mat4::IDENTITY;
        for (r, row) in l.iter().enumerate() {
            for (col, v) in row.iter().enumerate() {
                out.set(r, col, v * inv_det);
            }
            let lr = [row[0] * inv_det, row[1] * inv_det, row[2] * inv_det];
            out.set(r, 3, -(lr[0] * t[0] + lr[1] * t[1] + lr[2] * t[2]));
        }
        Some(out)
    }

    /// Transforms a point (w = 1).
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        let mut out = [0.0f32; 3];
        for (r, o) in out.iter_mut().enumerate() {
            *o = self.get(r, 0) * p[0]
                + self.get(r, 1) * p[1]
                + self.get(r, 2) * p[2]
                + self.get(r, 3);
        }
        out
    }

    /// Largest absolute difference between two matrices' elements; the tests' and the
    /// restore path's measure of "the same matrix".
    pub fn max_abs_diff(&self, other: &Mat4) -> f32 {
        self.m
            .iter()
            .zip(other.m.iter())
            .fold(0.0f32, |acc, (a, b)| acc.max((a - b).abs()))
    }

    /// True when every element is finite.
    pub fn is_finite(&self) -> bool {
        self.m.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Mat4 {
        Mat4::from_cols(
            [0.0, 2.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 3.0, 0.0],
            [4.0, 5.0, 6.0, 1.0],
        )
    }

    #[test]
    fn affine_product_equals_full_product() {
        let a = sample();
        let b = sample().mul(&sample());
        assert!(a.mul_affine(&b).max_abs_diff(&a.mul(&b)) < 1e-5);
    }

    // The affine product as it was first written, three rows and nothing else: whatever
    // shape mul_affine takes for speed must give these values.
    fn three_rows(a: &Mat4, b: &Mat4) -> Mat4 {
        let (a, b) = (&a.m, &b.m);
        let mut out = Mat4::IDENTITY.m;
        for c in 0..4 {
            for r in 0..3 {
                out[c * 4 + r] =
                    a[r] * b[c * 4] + a[4 + r] * b[c * 4 + 1] + a[8 + r] * b[c * 4 + 2];
            }
        }
        for r in 0..3 {
            out[12 + r] += a[12 + r];
        }
        Mat4 { m: out }
    }

    #[test]
    fn affine_product_equals_three_rows_and_keeps_the_last_row() {
        use crate::pose::{EulerOrder, SpatialPose};
        let mut seed = 0x9e37_79b9_u32;
        let mut next = |range: f32| {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            ((seed >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0) * range
        };
        let mut pose = || {
            let mut p = SpatialPose::new(
                [next(180.0), next(180.0), next(180.0)],
                [next(2.0), next(2.0), next(2.0)],
                [next(5.0), next(5.0), next(5.0)],
            );
            p.convert(EulerOrder::Zxy);
            p.transform
        };
        for _ in 0..2000 {
            let (a, b) = (pose(), pose());
            let reference = three_rows(&a, &b);
            // The three-row form (targets without SIMD) is the reference, bit for bit.
            let three = a.mul_affine_rows::<3>(&b);
            assert!(three
                .m
                .iter()
                .zip(&reference.m)
                .all(|(x, y)| x.to_bits() == y.to_bits()));
            // The four-row form: the same bits in the three rows that vary, and a last row
            // of zeros (either sign) and 1.
            let four = a.mul_affine_rows::<4>(&b);
            for c in 0..4 {
                for r in 0..3 {
                    let (x, y) = (four.m[c * 4 + r], reference.m[c * 4 + r]);
                    assert_eq!(x.to_bits(), y.to_bits(), "{four:?}");
                }
            }
            for i in [3, 7, 11] {
                assert_eq!(four.m[i], 0.0, "{four:?}");
            }
            assert_eq!(four.m[15].to_bits(), 1.0f32.to_bits(), "{four:?}");
            assert_eq!(a.mul_affine(&b), reference);
        }
    }

    #[test]
    fn affine_inverse_undoes_the_matrix() {
        let a = sample();
        let inv = a.inverse_affine().expect("invertible");
        assert!(a.mul(&inv).max_abs_diff(&Mat4::IDENTITY) < 1e-6);
        assert!(inv.mul(&a).max_abs_diff(&Mat4::IDENTITY) < 1e-6);
    }

    #[test]
    fn singular_matrix_has_no_inverse() {
        let mut a = Mat4::IDENTITY;
        a.set(1, 1, 0.0);
        assert!(a.inverse_affine().is_none());
        a.set(1, 1, f32::NAN);
        assert!(a.inverse_affine().is_none());
    }

    #[test]
    fn transform_point_applies_translation() {
        assert_eq!(sample().transform_point([1.0, 0.0, 0.0]), [4.0, 7.0, 6.0]);
    }
}
