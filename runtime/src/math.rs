//! Scalar helpers shared by generated kernels and the solver, and the elementary functions they
//! call.
//!
//! [`sin`], [`cos`], [`sin_cos`] (and the [`Float`] methods the solver uses) are the standard
//! library's `f64` methods with the `std` feature, which call the platform's math library, and
//! the `libm` crate's (a Rust port of musl's) without it. The two agree bit for bit on most inputs
//! but not on all (`sin` and `cos` may differ in the last bit); the test
//! `libm_and_std_agree_on_the_solver_functions` counts where, on this machine.

use core::f64::consts::{PI, TAU};

/// `sin(x)`: `f64::sin` with `std`, `libm::sin` without.
#[inline]
pub fn sin(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.sin();
    #[cfg(not(feature = "std"))]
    return libm::sin(x);
}

/// `cos(x)`: `f64::cos` with `std`, `libm::cos` without.
#[inline]
pub fn cos(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.cos();
    #[cfg(not(feature = "std"))]
    return libm::cos(x);
}

/// `e^x`: `f64::exp` with `std`, `libm::exp` without.
#[inline]
pub fn exp(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.exp();
    #[cfg(not(feature = "std"))]
    return libm::exp(x);
}

/// `ln(x)`: `f64::ln` with `std`, `libm::log` without.
#[inline]
pub fn ln(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.ln();
    #[cfg(not(feature = "std"))]
    return libm::log(x);
}

/// `(sin(x), cos(x))`: `f64::sin_cos` with `std`, `libm::sincos` without.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    #[cfg(feature = "std")]
    return x.sin_cos();
    #[cfg(not(feature = "std"))]
    return libm::sincos(x);
}

/// The `f64` methods of the standard library that `core` lacks, for the `no_std` build: the
/// solver's modules import it only without `std`, where `x.ln()` then resolves to these (the
/// `libm` crate's functions); with `std` the inherent methods are used.
pub trait Float: Copy {
    /// Square root (`libm::sqrt`, correctly rounded like every IEEE square root).
    fn sqrt(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// `e^self`.
    fn exp(self) -> Self;
    /// `self^e`.
    fn powf(self, e: Self) -> Self;
    /// `self^n` by repeated squaring, the multiplications of compiler-rt's `__powidf2` in its
    /// order. `f64::powi` leaves its rounding unspecified (with a constant exponent an optimized
    /// build may evaluate it otherwise), so the two can differ in the last bit.
    fn powi(self, n: i32) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Sine and cosine.
    fn sin_cos(self) -> (Self, Self);
    /// Nearest integer, half-way cases away from zero.
    fn round(self) -> Self;
    /// Largest integer not above `self`.
    fn floor(self) -> Self;
}

impl Float for f64 {
    #[inline]
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
    }
    #[inline]
    fn ln(self) -> f64 {
        libm::log(self)
    }
    #[inline]
    fn exp(self) -> f64 {
        libm::exp(self)
    }
    #[inline]
    fn powf(self, e: f64) -> f64 {
        libm::pow(self, e)
    }
    #[inline]
    fn powi(self, n: i32) -> f64 {
        let (mut a, mut b, mut r) = (self, n, 1.0);
        loop {
            if b & 1 != 0 {
                r *= a;
            }
            b /= 2;
            if b == 0 {
                break;
            }
            a *= a;
        }
        if n < 0 {
            1.0 / r
        } else {
            r
        }
    }
    #[inline]
    fn sin(self) -> f64 {
        libm::sin(self)
    }
    #[inline]
    fn cos(self) -> f64 {
        libm::cos(self)
    }
    #[inline]
    fn sin_cos(self) -> (f64, f64) {
        libm::sincos(self)
    }
    #[inline]
    fn round(self) -> f64 {
        libm::round(self)
    }
    #[inline]
    fn floor(self) -> f64 {
        libm::floor(self)
    }
}

/// Wraps an angle difference to (-pi, pi].
///
/// This is the convention of every wrapped tracking error (by default the base heading and the
/// continuous joints; the spec's `base.wrap_heading` and `wrap` keys choose, `Ocp::STATE_WRAPS`):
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

    /// `libm` against the standard library (the platform's math library) on this machine:
    /// inputs from a fixed xorshift stream over the solver's ranges. The correctly rounded
    /// functions (sqrt, round, floor) must agree bit for bit; for sin, cos, ln, exp, powf and
    /// powi (whose rounding std leaves unspecified) the count of differences is printed, and
    /// none may exceed one unit in the last place (four for powi).
    #[cfg(feature = "std")]
    #[test]
    fn libm_and_std_agree_on_the_solver_functions() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        let n = 200_000;
        let mut diff = [0usize; 6];
        for _ in 0..n {
            // Angles over several turns, positive values over 30 orders of magnitude.
            let angle = (next() - 0.5) * 40.0;
            let pos = 10f64.powf(next() * 30.0 - 15.0);
            let e = (next() - 0.5) * 4.0;
            assert_eq!(Float::sqrt(pos).to_bits(), pos.sqrt().to_bits());
            assert_eq!(Float::round(angle).to_bits(), angle.round().to_bits());
            assert_eq!(Float::floor(angle).to_bits(), angle.floor().to_bits());
            for k in [-3, 0, 1, 2, 3, 7] {
                let (a, b) = (Float::powi(angle, k), angle.powi(k));
                // Four multiplications at most for these exponents, each rounded: a few ulps.
                assert!(ulps(a, b) <= 4, "{angle}^{k}: {a} vs {b}");
                diff[5] += (a != b) as usize;
            }
            let (s, c) = Float::sin_cos(angle);
            assert_eq!((s, c), (Float::sin(angle), Float::cos(angle)));
            let pairs = [
                (s, angle.sin()),
                (c, angle.cos()),
                (Float::ln(pos), pos.ln()),
                (Float::exp(angle), angle.exp()),
                (Float::powf(pos, e), pos.powf(e)),
            ];
            for (d, (a, b)) in diff.iter_mut().zip(pairs) {
                assert!(ulps(a, b) <= 1, "{angle} {pos} {e}: {a} vs {b}");
                *d += (a != b) as usize;
            }
        }
        println!(
            "libm vs std over {n} inputs, last-bit differences: sin {}, cos {}, ln {}, exp {}, powf {}, powi {}",
            diff[0], diff[1], diff[2], diff[3], diff[4], diff[5]
        );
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
