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

#[cfg(test)]
mod tests {
    use super::*;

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
