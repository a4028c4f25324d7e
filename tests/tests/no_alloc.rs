//! No generated kernel allocates: every kernel of both reference problems is called, through the
//! trait (slices) and directly (arrays), under a counting global allocator.

use mpc_generated::{FetchSeed, Tiago};
use mpc_runtime::alloc_count::{allocations, CountingAllocator};
use mpc_runtime::Ocp;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Buffers for one problem, allocated before counting starts.
struct Buffers {
    w: Vec<f64>,
    p: Vec<f64>,
    phi: Vec<f64>,
    g: Vec<f64>,
    grad: Vec<f64>,
    phi_jac: Vec<f64>,
    g_jac: Vec<f64>,
    hess: Vec<f64>,
    lam_phi: Vec<f64>,
    lam_g: Vec<f64>,
    tgrad: Vec<f64>,
    thess: Vec<f64>,
}

fn buffers<P: Ocp>() -> Buffers {
    Buffers {
        w: (0..P::NW).map(|i| 0.1 * i as f64).collect(),
        p: (0..P::NP).map(|i| 0.05 * i as f64).collect(),
        phi: vec![0.0; P::NX],
        g: vec![0.0; P::NG],
        grad: vec![0.0; P::NW],
        phi_jac: vec![0.0; P::NX * P::NW],
        g_jac: vec![0.0; P::NG * P::NW],
        hess: vec![0.0; P::NW * P::NW],
        lam_phi: vec![1.0; P::NX],
        lam_g: vec![1.0; P::NG],
        tgrad: vec![0.0; P::NX],
        thess: vec![0.0; P::NX * P::NX],
    }
}

fn call_all<P: Ocp>(b: &mut Buffers) -> f64 {
    let mut acc = P::stage_values(&b.w, &b.p, &mut b.phi, &mut b.g);
    P::stage_jacobians(&b.w, &b.p, &mut b.grad, &mut b.phi_jac, &mut b.g_jac);
    P::stage_hessian(&b.w, &b.p, &b.lam_phi, &b.lam_g, &mut b.hess);
    acc += P::terminal_value(&b.w[..P::NX], &b.p);
    P::terminal_gradient(&b.w[..P::NX], &b.p, &mut b.tgrad);
    P::terminal_hessian(&b.w[..P::NX], &b.p, &mut b.thess);
    // A wrongly sized slice: no panic, no allocation, NaN.
    acc += P::stage_values(&b.w[1..], &b.p, &mut b.phi, &mut b.g).is_nan() as u8 as f64;
    acc + b.hess.iter().sum::<f64>() + b.phi_jac[0] + b.g_jac.first().copied().unwrap_or(0.0)
}

#[test]
fn kernels_do_not_allocate() {
    let mut fetch = buffers::<FetchSeed>();
    let mut tiago = buffers::<Tiago>();
    let (mut w, p) = ([0.3; mpc_generated::fetch_seed::NW], [0.2; mpc_generated::fetch_seed::NP]);
    let (mut phi, mut g) = ([0.0; mpc_generated::fetch_seed::NX], [0.0; mpc_generated::fetch_seed::NG]);
    let before = allocations();
    let mut acc = 0.0;
    for k in 0..100 {
        fetch.w[2] = 0.01 * k as f64;
        tiago.w[2] = 0.01 * k as f64;
        acc += call_all::<FetchSeed>(&mut fetch);
        acc += call_all::<Tiago>(&mut tiago);
        w[0] = k as f64;
        acc +=
            mpc_generated::fetch_seed::kernels::stage_values(std::hint::black_box(&w), &p, &mut phi, &mut g);
    }
    let after = allocations();
    assert!(acc.is_finite());
    assert_eq!(after - before, 0, "generated kernels allocated {} times", after - before);
}
