//! Unit quaternions for the rotations of joints with more than one rotation channel, where
//! blending Euler angles one by one bends the path (the gimbal artefacts): slerp for two
//! rotations, a C1 cubic in the tangent space for four, and the way back to Euler angles
//! that stays nearest to where the Euler blend would have put them.
//!
//! Conventions are [`pose`](crate::pose)'s: Euler angles in degrees, composed in the
//! order's letters (`xyz` is Rx·Ry·Rz with column vectors), so a rotation's quaternion is
//! the product of the three axis quaternions in the same order. Every blend takes the
//! shorter arc between two rotations (a quaternion and its negative are one rotation).

use crate::math::Vec3;
use crate::pose::{Channels, EulerOrder};

const RAD_TO_DEG: f32 = 180.0 / core::f32::consts::PI;

/// Below this cosine of the middle Euler angle the first and last angles turn about one
/// axis and only their combination is known (the gimbal lock); [`euler_near`] then splits
/// the combination nearest to the reference. The value is `rotation_from_matrix`'s.
const LOCK_COS: f32 = 1e-6;

/// A quaternion `w + xi + yj + zk`; the rotations here are unit ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat {
    /// The real part: the cosine of half the rotation angle.
    pub w: f32,
    /// The imaginary part: the rotation axis times the sine of half the angle.
    pub v: Vec3,
}

impl Quat {
    /// No rotation.
    pub const IDENTITY: Quat = Quat {
        w: 1.0,
        v: [0.0; 3],
    };

    /// The rotation by `deg` degrees about axis 0, 1 or 2 (x, y, z).
    pub fn about_axis(axis: usize, deg: f32) -> Quat {
        // Halving is exact; the sine and cosine of degrees are core's single-precision ones.
        let (s, c) = crate::trig::sin_cos_deg(deg * 0.5);
        let mut v = [0.0; 3];
        if let Some(slot) = v.get_mut(axis) {
            *slot = s;
        }
        Quat { w: c, v }
    }

    /// The rotation of Euler angles (degrees, indexed by axis) in `order`.
    pub fn from_euler(rotation_deg: Vec3, order: EulerOrder) -> Quat {
        let [i, j, k] = order.axes();
        Quat::about_axis(i, rotation_deg[i])
            .compose(Quat::about_axis(j, rotation_deg[j]))
            .compose(Quat::about_axis(k, rotation_deg[k]))
    }

    /// The Hamilton product `self · rhs` (the rotation `rhs`, then `self`).
    pub fn compose(self, rhs: Quat) -> Quat {
        let [x1, y1, z1] = self.v;
        let [x2, y2, z2] = rhs.v;
        let (w1, w2) = (self.w, rhs.w);
        Quat {
            w: w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            v: [
                w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            ],
        }
    }

    /// The conjugate: the inverse rotation of a unit quaternion.
    pub fn conjugate(self) -> Quat {
        Quat {
            w: self.w,
            v: [-self.v[0], -self.v[1], -self.v[2]],
        }
    }

    /// The four-dimensional dot product.
    pub fn dot(self, other: Quat) -> f32 {
        self.w * other.w + self.v[0] * other.v[0] + self.v[1] * other.v[1] + self.v[2] * other.v[2]
    }

    /// The negative: the same rotation.
    pub fn negated(self) -> Quat {
        Quat {
            w: -self.w,
            v: [-self.v[0], -self.v[1], -self.v[2]],
        }
    }

    /// Scaled to unit length; the identity when the length is zero or not finite.
    pub fn normalized(self) -> Quat {
        let n = libm::sqrtf(self.dot(self));
        if n.is_finite() && n > 0.0 {
            let k = 1.0 / n;
            Quat {
                w: self.w * k,
                v: [self.v[0] * k, self.v[1] * k, self.v[2] * k],
            }
        } else {
            Quat::IDENTITY
        }
    }

    /// The logarithm of a unit quaternion on the shorter arc: the rotation axis times half
    /// the angle (radians), for the representative with `w >= 0`.
    pub fn log(self) -> Vec3 {
        let q = if self.w < 0.0 { self.negated() } else { self };
        let s = libm::sqrtf(q.v[0] * q.v[0] + q.v[1] * q.v[1] + q.v[2] * q.v[2]);
        // θ / sin θ, which tends to 1 (first order) for a small rotation.
        let k = if s > 1e-7 {
            libm::atan2f(s, q.w) / s
        } else {
            1.0
        };
        [q.v[0] * k, q.v[1] * k, q.v[2] * k]
    }

    /// The inverse of [`Quat::log`]: the unit quaternion of half-angle vector `h`.
    pub fn exp(h: Vec3) -> Quat {
        let theta = libm::sqrtf(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
        // In degrees for core's single-precision sine and cosine: the conversion rounds θ by
        // half an ulp, which costs sin θ at most about an ulp for the half-angles here (up
        // to π/2 from log, a few radians in the cubic's differences).
        let (s, c) = crate::trig::sin_cos_deg(theta * RAD_TO_DEG);
        // sin θ / θ, with its series where the division would lose everything.
        let k = if theta > 1e-4 {
            s / theta
        } else {
            1.0 - theta * theta / 6.0
        };
        Quat {
            w: c,
            v: [h[0] * k, h[1] * k, h[2] * k],
        }
    }

    /// The rotation matrix (row-major 3x3) of a unit quaternion.
    pub fn to_matrix(self) -> [[f32; 3]; 3] {
        let Quat { w, v: [x, y, z] } = self;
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

    /// Spherical linear interpolation from `self` (`u = 0`) to `to` (`u = 1`) along the
    /// shorter arc, at constant angular speed: `self · exp(u · log(self⁻¹ · to))`.
    pub fn slerp(self, to: Quat, u: f32) -> Quat {
        let h = self.conjugate().compose(to).log();
        self.compose(Quat::exp(scaled(h, u))).normalized()
    }
}

fn scaled(v: Vec3, k: f32) -> Vec3 {
    [v[0] * k, v[1] * k, v[2] * k]
}

fn sum(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn difference(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The C1 cubic through four rotations `keys` (`q0..=q3`) on the segment from `q1`
/// (`u = 0`) to `q2` (`u = 1`): the rotations' version of
/// [`catmull_rom_weights`](crate::curve::catmull_rom_weights).
///
/// Each key's tangent is an angular velocity in its own frame, the finite difference
/// `(log(q⁻¹ q_next) − log(q⁻¹ q_previous)) / (seconds between the neighbours)`, so two
/// segments meeting at a key share it and the rotation's speed is continuous there. The
/// segment is the cumulative Bézier form of that Hermite curve (Kim, Kim and Shin, 1995):
/// `q1 · exp(β1 ω1) · exp(β2 ω2) · exp(β3 ω3)` with `β1 = 1 − (1 − u)³`, `β2 = 3u² − 2u³`,
/// `β3 = u³`. It is `q1` at `u = 0` and `q2` at `u = 1` (up to rounding), and when every
/// key turns about one common axis it is the scalar cubic of the angle exactly.
/// `durations_s` follow the scalar weights' rules (a bad duration counts as its
/// neighbour's).
pub fn cubic(keys: [Quat; 4], durations_s: [f32; 3], u: f32) -> Quat {
    let u = crate::curve::unit(u);
    let [q0, q1, q2, q3] = keys;
    let (start_share, end_share) = crate::curve::tangent_shares(durations_s);
    // The tangents times the segment's duration over 3: the Bézier control offsets.
    let forward = q1.conjugate().compose(q2).log();
    let backward = q1.conjugate().compose(q0).log();
    let w1 = scaled(difference(forward, backward), start_share / 3.0);
    let into = q2.conjugate().compose(q3).log();
    // log(q2⁻¹ q1) is −log(q1⁻¹ q2): the same arc seen from its other end.
    let w3 = scaled(sum(into, forward), end_share / 3.0);
    let a = q1.compose(Quat::exp(w1));
    let b = q2.compose(Quat::exp(scaled(w3, -1.0)));
    let w2 = a.conjugate().compose(b).log();
    let v = 1.0 - u;
    let b1 = 1.0 - v * v * v;
    let b2 = u * u * (3.0 - 2.0 * u);
    let b3 = u * u * u;
    q1.compose(Quat::exp(scaled(w1, b1)))
        .compose(Quat::exp(scaled(w2, b2)))
        .compose(Quat::exp(scaled(w3, b3)))
        .normalized()
}

/// `x` plus the multiple of 360 that brings it nearest to `reference`.
fn unwrap_deg(x: f32, reference: f32) -> f32 {
    let turns = libm::roundf((reference - x) / 360.0);
    x + turns * 360.0
}

/// The Euler angles (degrees, indexed by axis) in `order` of the rotation matrix `r`
/// (row-major, a pure rotation) nearest to `reference`.
///
/// Every rotation has two Euler triples in a range of 360 degrees, `(a, b, c)` and
/// `(a + 180, 180 − b, c + 180)`, and each angle may gain whole turns: this picks, of all of
/// them, the one whose angles are closest to the reference's in sum. At the gimbal lock
/// (the middle angle at ±90 degrees) the first and last angles turn about one axis and only
/// their sum (or difference) is fixed: it is split so that both move from the reference by
/// the same amount. So a blend whose reference is the Euler angles' own blend comes back in
/// the same branch, without turns or flips that a servo following one angle would see as a
/// jump.
pub fn euler_near(r: &[[f32; 3]; 3], order: EulerOrder, reference: Vec3) -> Vec3 {
    let [i, j, k] = order.axes();
    let sign = if order.is_cyclic() { 1.0f32 } else { -1.0f32 };
    let (ra, rb, rc) = (reference[i], reference[j], reference[k]);
    let sin_b = sign * r[i][k];
    let cos_b = libm::sqrtf(r[i][i] * r[i][i] + r[i][j] * r[i][j]);
    let b = libm::atan2f(sin_b, cos_b) * RAD_TO_DEG;
    let (a, b, c) = if cos_b > LOCK_COS {
        let a = libm::atan2f(-sign * r[j][k], r[k][k]) * RAD_TO_DEG;
        let c = libm::atan2f(-sign * r[i][j], r[i][i]) * RAD_TO_DEG;
        let near = |a: f32, b: f32, c: f32| {
            let t = (unwrap_deg(a, ra), unwrap_deg(b, rb), unwrap_deg(c, rc));
            let cost = (t.0 - ra).abs() + (t.1 - rb).abs() + (t.2 - rc).abs();
            (t, cost)
        };
        let (first, cost_first) = near(a, b, c);
        let (second, cost_second) = near(a + 180.0, 180.0 - b, c + 180.0);
        if cost_second < cost_first {
            second
        } else {
            first
        }
    } else {
        // Ri(a)·Rj(±90)·Rk(c) = Ri(a + σc)·Rj(±90): with c = 0, column j gives the
        // combination directly (as rotation_from_matrix reads it).
        let combined = libm::atan2f(sign * r[k][j], r[j][j]) * RAD_TO_DEG;
        let sigma = if (sin_b >= 0.0) == (sign > 0.0) {
            1.0
        } else {
            -1.0
        };
        let error = unwrap_deg(combined, ra + sigma * rc) - (ra + sigma * rc);
        (
            ra + 0.5 * error,
            unwrap_deg(b, rb),
            rc + sigma * 0.5 * error,
        )
    };
    let mut out = [0.0f32; 3];
    out[i] = a;
    out[j] = b;
    out[k] = c;
    out
}

/// The rotation of a joint with more than one rotation channel, blended as quaternions.
/// `keys` are the full Euler angles (degrees) of the rotations blended, `euler` is what
/// blending their angles one by one gives (the reference for the way back, see
/// [`euler_near`]), `channels` the joint's; `blend` makes the quaternion from the keys'.
///
/// When the keys differ in at most one angle, `euler` is returned as it is: turning one
/// axis between fixed rotations on either side is a great circle, so the two ways pass
/// through the same rotations (for a change below 180 degrees; above, the angles go the way
/// they say, as a servo following them has to), and the Euler angles need no round trip.
/// Axes outside `channels` keep `euler`'s angle, so the joint turns only where it can.
pub(crate) fn blend_rotation<const M: usize>(
    keys: &[Vec3; M],
    euler: Vec3,
    order: EulerOrder,
    channels: Channels,
    blend: impl FnOnce([Quat; M]) -> Quat,
) -> Vec3 {
    if moving_axes(|| keys.iter().copied()) < 2 {
        return euler;
    }
    back_to_euler(
        blend(keys.map(|k| Quat::from_euler(k, order))),
        euler,
        order,
        channels,
    )
}

/// How many of the three angles differ between the rotations that `keys` lists (full
/// Euler angles; called again for each pass).
pub(crate) fn moving_axes<I: Iterator<Item = Vec3>>(keys: impl Fn() -> I) -> usize {
    let Some(k0) = keys().next() else {
        return 0;
    };
    (0..3).filter(|&a| keys().any(|k| k[a] != k0[a])).count()
}

/// The Euler angles of `q` nearest to `euler` (see [`euler_near`]), on the axes of
/// `channels` only; the other axes keep `euler`'s angles.
pub(crate) fn back_to_euler(q: Quat, euler: Vec3, order: EulerOrder, channels: Channels) -> Vec3 {
    let near = euler_near(&q.to_matrix(), order, euler);
    let mut out = euler;
    for (a, angle) in out.iter_mut().enumerate() {
        if channels.contains(Channels::rotate_axis(a)) {
            *angle = near[a];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::rotation_matrix;

    fn max_diff(a: &[[f32; 3]; 3], b: &[[f32; 3]; 3]) -> f32 {
        let mut m = 0.0f32;
        for r in 0..3 {
            for c in 0..3 {
                m = m.max((a[r][c] - b[r][c]).abs());
            }
        }
        m
    }

    fn lcg(seed: &mut u32, range: f32) -> f32 {
        *seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        ((*seed >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0) * range
    }

    #[test]
    fn euler_quaternion_is_the_euler_matrix() {
        let mut seed = 7;
        for _ in 0..2000 {
            let e = [
                lcg(&mut seed, 400.0),
                lcg(&mut seed, 400.0),
                lcg(&mut seed, 400.0),
            ];
            for order in EulerOrder::ALL {
                let q = Quat::from_euler(e, order);
                assert!(max_diff(&q.to_matrix(), &rotation_matrix(e, order)) < 1e-5);
            }
        }
    }

    #[test]
    fn log_and_exp_undo_each_other() {
        let mut seed = 11;
        for _ in 0..1000 {
            let h = [
                lcg(&mut seed, 1.5),
                lcg(&mut seed, 1.5),
                lcg(&mut seed, 1.5),
            ];
            let back = Quat::exp(h).log();
            let n = libm::sqrtf(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
            if n < 1.5 {
                for a in 0..3 {
                    assert!((back[a] - h[a]).abs() < 1e-5, "{h:?} {back:?}");
                }
            }
        }
        assert_eq!(Quat::exp([0.0; 3]), Quat::IDENTITY);
    }

    #[test]
    fn euler_near_converts_back_and_stays_near_the_reference() {
        let mut seed = 3;
        for _ in 0..3000 {
            // Near-lock middle angles included: one draw in eight sits at ±90.
            let mut e = [
                lcg(&mut seed, 170.0),
                lcg(&mut seed, 89.0),
                lcg(&mut seed, 170.0),
            ];
            if lcg(&mut seed, 1.0) > 0.75 {
                e[1] = if e[1] > 0.0 { 90.0 } else { -90.0 };
            }
            for order in EulerOrder::ALL {
                let [_, j, _] = order.axes();
                let mut angles = [0.0; 3];
                let axes = order.axes();
                angles[axes[0]] = e[0];
                angles[j] = e[1];
                angles[axes[2]] = e[2];
                let m = rotation_matrix(angles, order);
                // The reference a few degrees and some turns away: the same triple comes back.
                let mut reference = angles;
                reference[axes[0]] += 360.0 + lcg(&mut seed, 3.0);
                reference[axes[2]] -= 720.0 + lcg(&mut seed, 3.0);
                let got = euler_near(&m, order, reference);
                assert!(
                    max_diff(&rotation_matrix(got, order), &m) < 1e-4,
                    "{order} {angles:?} -> {got:?}"
                );
                if e[1].abs() < 89.0 {
                    assert!(
                        (got[axes[0]] - (angles[axes[0]] + 360.0)).abs() < 1e-2,
                        "{got:?}"
                    );
                    assert!(
                        (got[axes[2]] - (angles[axes[2]] - 720.0)).abs() < 1e-2,
                        "{got:?}"
                    );
                }
                // The other triple of the same rotation, asked for by its reference.
                let mut other = angles;
                other[axes[0]] += 180.0;
                other[j] = 180.0 - angles[j];
                other[axes[2]] += 180.0;
                let got = euler_near(&m, order, other);
                assert!(max_diff(&rotation_matrix(got, order), &m) < 1e-4);
                if e[1].abs() < 89.0 {
                    for a in 0..3 {
                        assert!(
                            (got[a] - other[a]).abs() < 1e-2,
                            "{order} {other:?} {got:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn at_the_lock_the_split_is_nearest_to_the_reference() {
        for order in EulerOrder::ALL {
            let [i, j, k] = order.axes();
            for b in [90.0f32, -90.0] {
                let mut angles = [0.0; 3];
                angles[i] = 10.0;
                angles[j] = b;
                angles[k] = 25.0;
                let m = rotation_matrix(angles, order);
                let got = euler_near(&m, order, angles);
                assert!(max_diff(&rotation_matrix(got, order), &m) < 1e-5, "{order}");
                for a in 0..3 {
                    assert!((got[a] - angles[a]).abs() < 1e-3, "{order} {b}: {got:?}");
                }
            }
        }
    }

    #[test]
    fn slerp_takes_the_shorter_arc() {
        let a = Quat::about_axis(2, 170.0);
        let b = Quat::about_axis(2, -170.0);
        // 20 degrees through 180, not 340 through 0.
        let mid = a.slerp(b, 0.5).to_matrix();
        assert!(max_diff(&mid, &rotation_matrix([0.0, 0.0, 180.0], EulerOrder::Xyz)) < 1e-5);
        // A negated key is the same rotation, so the same path.
        let mid2 = a.slerp(b.negated(), 0.5).to_matrix();
        assert!(max_diff(&mid, &mid2) < 1e-5);
    }

    #[test]
    fn cubic_about_one_axis_is_the_scalar_cubic() {
        use crate::curve::{catmull_rom_weights, cubic as scalar};
        let angles = [-20.0f32, 10.0, 50.0, 60.0];
        let d = [0.5, 1.5, 1.0];
        let keys = angles.map(|a| Quat::about_axis(1, a));
        for n in 0..=10 {
            let u = n as f32 / 10.0;
            let want = scalar(angles, catmull_rom_weights(u, d));
            let got = cubic(keys, d, u).to_matrix();
            let m = rotation_matrix([0.0, want, 0.0], EulerOrder::Xyz);
            assert!(max_diff(&got, &m) < 2e-5, "{u}");
        }
    }
}
