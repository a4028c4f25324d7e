//! Scalar helpers shared by generated kernels and the solver.

use core::f64::consts::{PI, TAU};

/// Wraps an angle difference to (-pi, pi].
///
/// This is the convention of every wrapped tracking error (the base heading, continuous joints):
/// `wrap_angle(a) == a` whenever `-pi < a <= pi`, so the cost equals the seed's unwrapped formula
/// there. Its derivative is 1 everywhere except at the jumps (odd multiples of pi), where the
/// generated derivatives use 1 as well. A non-finite input gives NaN.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let r = a - TAU * (a / TAU).round();
    if r <= -PI {
        r + TAU
    } else if r > PI {
        r - TAU
    } else {
        r
    }
}

/// How far from 1 the squared norm of a target's quaternion may be.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// Whether every pose of `poses` (`[x, y, z, qw, qx, qy, qz]` each, end to end) has a unit
/// quaternion: `| |q|^2 - 1 | <= QUATERNION_NORM_TOLERANCE`. A length that is not a multiple of 7
/// is not a list of poses.
pub fn unit_quaternions(poses: &[f64]) -> bool {
    poses.len() % 7 == 0
        && poses.chunks_exact(7).all(|t| {
            let n2 = t[3] * t[3] + t[4] * t[4] + t[5] * t[5] + t[6] * t[6];
            (n2 - 1.0).abs() <= QUATERNION_NORM_TOLERANCE
        })
}

/// A pose `[x, y, z, qw, qx, qy, qz]` from a rotation (row-major, entries 0..9) and a
/// translation (entries 9..12): the quaternion of the rotation by Shepperd's method (the largest
/// of `w, x, y, z` is found first, so no division is by a small number), with `qw >= 0`.
///
/// This is how the generated `fk` functions report a link's pose; the rotation is assumed
/// orthonormal (as forward kinematics gives it).
pub fn pose_from_matrix(m: &[f64; 12]) -> [f64; 7] {
    let r = |i: usize, j: usize| m[3 * i + j];
    let tr = r(0, 0) + r(1, 1) + r(2, 2);
    let (w, x, y, z);
    if tr >= r(0, 0) && tr >= r(1, 1) && tr >= r(2, 2) {
        let s = 2.0 * (1.0 + tr).max(0.0).sqrt();
        w = 0.25 * s;
        x = (r(2, 1) - r(1, 2)) / s;
        y = (r(0, 2) - r(2, 0)) / s;
        z = (r(1, 0) - r(0, 1)) / s;
    } else if r(0, 0) >= r(1, 1) && r(0, 0) >= r(2, 2) {
        let s = 2.0 * (1.0 + r(0, 0) - r(1, 1) - r(2, 2)).max(0.0).sqrt();
        w = (r(2, 1) - r(1, 2)) / s;
        x = 0.25 * s;
        y = (r(0, 1) + r(1, 0)) / s;
        z = (r(0, 2) + r(2, 0)) / s;
    } else if r(1, 1) >= r(2, 2) {
        let s = 2.0 * (1.0 + r(1, 1) - r(0, 0) - r(2, 2)).max(0.0).sqrt();
        w = (r(0, 2) - r(2, 0)) / s;
        x = (r(0, 1) + r(1, 0)) / s;
        y = 0.25 * s;
        z = (r(1, 2) + r(2, 1)) / s;
    } else {
        let s = 2.0 * (1.0 + r(2, 2) - r(0, 0) - r(1, 1)).max(0.0).sqrt();
        w = (r(1, 0) - r(0, 1)) / s;
        x = (r(0, 2) + r(2, 0)) / s;
        y = (r(1, 2) + r(2, 1)) / s;
        z = 0.25 * s;
    }
    let sign = if w < 0.0 { -1.0 } else { 1.0 };
    let n = (w * w + x * x + y * y + z * z).sqrt();
    let k = if n > 0.0 { sign / n } else { 0.0 };
    [m[9], m[10], m[11], w * k, x * k, y * k, z * k]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternions_of_rotations() {
        // Rotations about each axis by angles that exercise every branch.
        for &a in &[0.0, 0.3, 1.5, 2.9, 3.1, -2.0] {
            let (s, c) = f64::sin_cos(a);
            let (h, hc) = f64::sin_cos(0.5 * a);
            let sign = if hc < 0.0 { -1.0 } else { 1.0 };
            let cases = [
                ([1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c], [hc, h, 0.0, 0.0]),
                ([c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c], [hc, 0.0, h, 0.0]),
                ([c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0], [hc, 0.0, 0.0, h]),
            ];
            for (rot, q) in cases {
                let mut m = [0.0; 12];
                m[..9].copy_from_slice(&rot);
                m[9..].copy_from_slice(&[1.0, 2.0, 3.0]);
                let pose = pose_from_matrix(&m);
                assert_eq!(&pose[..3], &[1.0, 2.0, 3.0]);
                for k in 0..4 {
                    assert!((pose[3 + k] - sign * q[k]).abs() < 1e-12, "{a}: {pose:?} vs {q:?}");
                }
            }
        }
    }

    #[test]
    fn identity_inside_the_principal_interval() {
        for &a in &[0.0, 1.0, -1.0, 3.0, -3.0, PI, -PI + 1e-12] {
            assert_eq!(wrap_angle(a), a);
        }
    }

    #[test]
    fn wraps_into_the_half_open_interval() {
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(TAU + 0.5) - 0.5).abs() < 1e-12);
        assert!((wrap_angle(-TAU - 0.5) + 0.5).abs() < 1e-12);
        for k in -50..50 {
            let a = 0.37 * k as f64;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            let turns = (a - w) / TAU;
            assert!((turns - turns.round()).abs() < 1e-9);
        }
        assert!(wrap_angle(f64::NAN).is_nan());
        assert!(wrap_angle(f64::INFINITY).is_nan());
    }
}
