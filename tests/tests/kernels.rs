//! Issue 15: the two evaluators that `mpc bench`'s kernel ratio compares compute the same thing.
//! At 200 seeded random stage points per reference spec, the generated kernels
//! (`Ocp::stage_values`, `stage_jacobians`, `stage_hessian`) and the generic path's tapes
//! (`mpc_generic::StageKernels`, the interpreter over the same expression graphs) have the same
//! structural nonzeros and bitwise the same values (measured: every difference 0, printed per
//! spec; both evaluate the same graph's operations in the same order, so the test asserts
//! equality). So the kernel ratio compares equal work.

use std::path::Path;

use mpc_generated::{FetchSafe, FetchSeed, Hsrb, Panda, Stretch, Tiago, TiagoWb};
use mpc_generic::StageKernels;
use mpc_runtime::Ocp;
use mpc_tests::rng::Rng;

const POINTS: usize = 200;

fn sorted<T: Ord + Clone>(v: &[T]) -> Vec<T> {
    let mut s = v.to_vec();
    s.sort();
    s
}

/// Largest `|a - b| / max(1, |a|)` over the pairs.
fn worst(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs() / x.abs().max(1.0)).fold(0.0, f64::max)
}

fn check<P: Ocp>(spec: &str, seed: u64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs").join(spec);
    let problem = mpc_spec::load(&path).expect("the reference spec loads");
    let mut tape = StageKernels::new(&problem);
    let sz = tape.sizes();
    assert_eq!((sz.nx, sz.nw, sz.ng, sz.np), (P::NX, P::NW, P::NG, P::NP), "{spec}: sizes");

    // The same structural nonzeros.
    let u16s =
        |v: &[(u16, u16)]| sorted(&v.iter().map(|&(r, c)| (r as usize, c as usize)).collect::<Vec<_>>());
    assert_eq!(
        sorted(tape.grad_nz()),
        sorted(&P::COST_GRAD_NZ.iter().map(|&i| i as usize).collect::<Vec<_>>())
    );
    assert_eq!(sorted(tape.phi_jac_nz()), u16s(P::PHI_JAC_NZ), "{spec}: phi Jacobian pattern");
    assert_eq!(sorted(tape.g_jac_nz()), u16s(P::G_JAC_NZ), "{spec}: g Jacobian pattern");
    assert_eq!(sorted(tape.hess_nz()), u16s(P::HESS_NZ), "{spec}: Hessian pattern");

    let (nx, nw, ng) = (P::NX, P::NW, P::NG);
    let mut rng = Rng::new(seed);
    let (mut phi, mut g) = (vec![0.0; nx], vec![0.0; ng]);
    let (mut grad, mut jphi, mut jg) = (vec![0.0; nw], vec![0.0; nx * nw], vec![0.0; ng * nw]);
    let mut hess = vec![0.0; nw * nw];
    let mut out = vec![0.0; tape.values_len().max(tape.jacobians_len()).max(tape.hessian_len())];
    let mut err = [0.0f64; 3];
    for _ in 0..POINTS {
        let w: Vec<f64> = (0..nw)
            .map(|i| {
                let (lo, hi) = (P::W_LOWER[i], P::W_UPPER[i]);
                if lo.is_finite() && hi.is_finite() {
                    rng.uniform(lo, hi)
                } else {
                    rng.uniform(-3.0, 3.0)
                }
            })
            .collect();
        let mut p: Vec<f64> = (0..P::NP).map(|_| rng.uniform(-2.0, 2.0)).collect();
        p[P::P_TUNE..P::P_TUNE + P::NTUNE].copy_from_slice(P::TUNING_DEFAULTS);
        if P::NT == 7 {
            let q: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            for c in 0..4 {
                p[P::P_TARGET + 3 + c] = q[c] / n;
            }
        }
        let lam_phi: Vec<f64> = (0..nx).map(|_| rng.uniform(-50.0, 50.0)).collect();
        let lam_g: Vec<f64> = (0..ng).map(|_| rng.uniform(-50.0, 50.0)).collect();

        // Values: [phi, g, l].
        let l = P::stage_values(&w, &p, &mut phi, &mut g);
        tape.values(&w, &p, &mut out);
        let mut generated = phi.clone();
        generated.extend(&g);
        generated.push(l);
        err[0] = err[0].max(worst(&generated, &out[..nx + ng + 1]));

        // Jacobians, in the tape's order.
        P::stage_jacobians(&w, &p, &mut grad, &mut jphi, &mut jg);
        tape.jacobians(&w, &p, &mut out);
        let mut generated: Vec<f64> = tape.grad_nz().iter().map(|&i| grad[i]).collect();
        generated.extend(tape.phi_jac_nz().iter().map(|&(r, c)| jphi[r * nw + c]));
        generated.extend(tape.g_jac_nz().iter().map(|&(r, c)| jg[r * nw + c]));
        err[1] = err[1].max(worst(&generated, &out[..tape.jacobians_len()]));

        // Lagrangian Hessian, lower triangle; the generated block is symmetric.
        P::stage_hessian(&w, &p, &lam_phi, &lam_g, &mut hess);
        tape.hessian(&w, &p, &lam_phi, &lam_g, &mut out);
        let generated: Vec<f64> = tape.hess_nz().iter().map(|&(r, c)| hess[r * nw + c]).collect();
        let upper: Vec<f64> = tape.hess_nz().iter().map(|&(r, c)| hess[c * nw + r]).collect();
        assert_eq!(generated, upper, "{spec}: the generated Hessian is symmetric");
        err[2] = err[2].max(worst(&generated, &out[..tape.hessian_len()]));
    }
    println!(
        "{spec}: largest relative difference values {:.1e}, Jacobians {:.1e}, Hessian {:.1e}; tape ops {:?}",
        err[0],
        err[1],
        err[2],
        tape.ops()
    );
    for (e, what) in err.iter().zip(["values", "Jacobians", "Hessian"]) {
        assert_eq!(*e, 0.0, "{spec}: {what} differ by {e:e} (relative)");
    }
}

#[test]
fn generated_kernels_and_tapes_agree_on_every_reference_spec() {
    check::<FetchSeed>("fetch_seed.yaml", 1);
    check::<FetchSafe>("fetch_safe.yaml", 2);
    check::<Tiago>("tiago.yaml", 3);
    check::<TiagoWb>("tiago_wb.yaml", 4);
    check::<Panda>("panda.yaml", 5);
    check::<Stretch>("stretch.yaml", 6);
    check::<Hsrb>("hsrb.yaml", 7);
}
