//! The true robot: a differential base integrated with RK4 substeps (finer than the MPC's dt, so
//! its Euler model is slightly wrong, as on a real robot) and joints integrating their velocities.

use mpc_runtime::Ocp;

/// Integrates the true robot over `dt` with `substeps` RK4 steps of the unicycle; joints
/// integrate exactly. Controls are clamped to the problem's bounds as actuators would.
///
/// Layout (checked by the runner): states `[x, y, theta, joints...]`, controls
/// `[v, omega, joint velocities...]`.
pub fn step<P: Ocp>(x: &mut [f64], u: &[f64], dt: f64, substeps: usize) {
    let clamp = |k: usize| u[k].clamp(P::W_LOWER[P::NX + k], P::W_UPPER[P::NX + k]);
    let (v, w) = (clamp(0), clamp(1));
    base_rk4(x, dt, substeps, |th| [v * th.cos(), v * th.sin(), w]);
    for j in 3..P::NX {
        x[j] += dt * clamp(j - 1);
    }
}

/// Integrates the base pose `x[0..3] = (x, y, theta)` over `dt` with `substeps` (at least one)
/// RK4 steps of `[xdot, ydot, thetadot] = f(theta)` (the velocity depends on the heading only: the
/// controls are held over the step).
pub fn base_rk4(x: &mut [f64], dt: f64, substeps: usize, f: impl Fn(f64) -> [f64; 3]) {
    let substeps = substeps.max(1);
    let h = dt / substeps as f64;
    for _ in 0..substeps {
        let k1 = f(x[2]);
        let k2 = f(x[2] + 0.5 * h * k1[2]);
        let k3 = f(x[2] + 0.5 * h * k2[2]);
        let k4 = f(x[2] + h * k3[2]);
        for i in 0..3 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}
