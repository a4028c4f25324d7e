//! The typed API beside the flat slices: the module's `Input` (named, fixed-size fields that
//! flatten into `mpc_runtime::solver::Params`), `state_at` / `control_at` / `u0` returning
//! arrays, and in `fk` the sphere centres as `[[f64; 3]; NSPHERE]`. Nothing here allocates, and
//! every item is `core`-only (docs/firmware.md).

use proc_macro2::{Ident, Literal, TokenStream};
use quote::quote;

use mpc_spec::{Problem, StateKind};

use crate::ocp::Sizes;

/// The module-level items: `NTARGET_ROWS`, `Input` with its methods, and the typed accessors of a
/// solution of `ty`.
pub(super) fn items(problem: &Problem, sz: Sizes, ty: &Ident) -> TokenStream {
    let input = input(problem, sz, ty);
    let target_rows = if sz.nt > 0 { quote!(N + 1) } else { quote!(0) };
    quote! {
        /// Rows of [`Input::targets`]: `N + 1` (one pose per stage) with an end-effector task, 0
        /// without one (`NT = 0`).
        pub const NTARGET_ROWS: usize = #target_rows;

        #input

        /// The states of stage `k` (`0..=N`) of a solution of this problem; `None` past the
        /// horizon.
        pub fn state_at(solution: &::mpc_runtime::solver::Solution, k: usize) -> Option<&[f64; NX]> {
            solution.state(k)?.try_into().ok()
        }

        /// The controls of stage `k` (`0..N`) of a solution of this problem; `None` past the
        /// horizon.
        pub fn control_at(solution: &::mpc_runtime::solver::Solution, k: usize) -> Option<&[f64; NU]> {
            solution.control(k)?.try_into().ok()
        }

        /// The command `U[0]` of the solver's last solution (`Solver::u0`) as an array. (The
        /// solver sizes `u0` to `NU`: the zeros of the fallback are never returned, they keep
        /// this free of panics.)
        pub fn u0(solver: &::mpc_runtime::Solver<#ty>) -> &[f64; NU] {
            solver.u0().try_into().unwrap_or(&[0.0; NU])
        }
    }
}

/// `Input` and its methods.
fn input(problem: &Problem, sz: Sizes, ty: &Ident) -> TokenStream {
    let has_task = sz.nt > 0;
    let has_obstacles = sz.nobs > 0;
    let targets_init = if has_task { quote!([fk::end_effector(&x0); NTARGET_ROWS]) } else { quote!([]) };
    let obstacles_init = if has_obstacles { quote!([[Self::padding(&x0); N + 1]; NOBS]) } else { quote!([]) };
    let target_doc = has_task.then(|| {
        quote! {
            /// The target of every stage is the end effector's pose at `x0` (`fk::end_effector`).
        }
    });
    let obstacles_doc = has_obstacles.then(|| {
        quote! {
            /// Every obstacle slot holds padding ([`Input::padding`]).
        }
    });
    let set_target = has_task.then(|| {
        quote! {
            /// Sets the end-effector target of every stage: `[x, y, z, qw, qx, qy, qz]` in the
            /// map frame, a unit quaternion (the solve is `InvalidInput` otherwise).
            pub fn set_target(&mut self, pose: [f64; 7]) {
                self.targets = [pose; NTARGET_ROWS];
            }
        }
    });
    let obstacle_fns = has_obstacles.then(|| obstacle_fns(problem));
    quote! {
        /// The inputs of one solve with named, fixed-size fields, flattened into the solver's
        /// flat [`Params`](::mpc_runtime::solver::Params) by [`Input::params`] without a copy.
        /// It holds `NX (N + 2) + 7 NTARGET_ROWS + OBS_DIM NOBS (N + 1)` floats: construct it
        /// once and fill it every cycle.
        #[derive(Debug, Clone, PartialEq)]
        pub struct Input {
            /// The measured state.
            pub x0: [f64; NX],
            /// The reference state of each stage `0..=N` (the planner's plan).
            pub reference: [[f64; NX]; N + 1],
            /// The end-effector target pose of each stage, `[x, y, z, qw, qx, qy, qz]` in the
            /// map frame with a unit quaternion (no rows without an end-effector task).
            pub targets: [[f64; 7]; NTARGET_ROWS],
            /// Obstacle points `[slot][stage]`, map frame, `OBS_DIM` coordinates (`(x, y)` or
            /// `(x, y, z)`); a slot with nothing in it holds padding (`Input::padding`).
            pub obstacles: [[[f64; OBS_DIM]; N + 1]; NOBS],
        }

        impl Input {
            /// Holding still at `x0`: the reference is `x0` on every stage.
            #target_doc
            #obstacles_doc
            pub fn at(x0: [f64; NX]) -> Self {
                Self { x0, reference: [x0; N + 1], targets: #targets_init, obstacles: #obstacles_init }
            }

            /// Sets the reference of every stage to `x` (a set point rather than a plan).
            pub fn set_reference(&mut self, x: [f64; NX]) {
                self.reference = [x; N + 1];
            }

            #set_target
            #obstacle_fns

            /// The solver's flat parameters, borrowing these arrays.
            pub fn params(&self) -> ::mpc_runtime::solver::Params<'_> {
                ::mpc_runtime::solver::Params {
                    x0: &self.x0,
                    xref: self.reference.as_flattened(),
                    obstacles: self.obstacles.as_flattened().as_flattened(),
                    targets: self.targets.as_flattened(),
                }
            }

            /// Solves for these inputs from `warm`: `solver.solve(&self.params(), warm)`, which
            /// allocates nothing and never panics.
            pub fn solve(
                &self,
                solver: &mut ::mpc_runtime::Solver<#ty>,
                warm: ::mpc_runtime::solver::WarmStart<'_>,
            ) -> ::mpc_runtime::solver::Report {
                solver.solve(&self.params(), warm)
            }
        }
    }
}

/// `Input::padding` and `Input::set_obstacles`: the padding rule of `mpc instance` and the
/// perception pipelines, a point `PAD_DISTANCE` (1 km) along the map's x axis from the base's
/// position in `x0` (from the origin for a fixed base), whose CBF rows never bind.
fn obstacle_fns(problem: &Problem) -> TokenStream {
    let base = problem.state_index(StateKind::BaseX).zip(problem.state_index(StateKind::BaseY));
    let place = match base {
        Some((ix, iy)) => {
            let (ix, iy) = (Literal::usize_unsuffixed(ix), Literal::usize_unsuffixed(iy));
            quote! {
                /// The point an empty obstacle slot holds: `PAD_DISTANCE` (1 km) along the map's x
                /// axis from the base's position in `x0` (`z = 0` for 3-D points), as `mpc
                /// instance` and the perception pipelines pad. Its CBF rows never bind, so it
                /// never changes the solution (`mpc_runtime::perception::PAD_DISTANCE` says why).
                pub fn padding(x0: &[f64; NX]) -> [f64; OBS_DIM] {
                    let mut p = [0.0; OBS_DIM];
                    p[0] = x0[#ix] + ::mpc_runtime::perception::PAD_DISTANCE;
                    p[1] = x0[#iy];
                    p
                }
            }
        }
        None => quote! {
            /// The point an empty obstacle slot holds: `PAD_DISTANCE` (1 km) along the map's x
            /// axis from the origin (the base is fixed; `x0` is not read), as `mpc instance`
            /// documents its padding. Its CBF rows never bind, so it never changes the solution
            /// (`mpc_runtime::perception::PAD_DISTANCE` says why).
            pub fn padding(_x0: &[f64; NX]) -> [f64; OBS_DIM] {
                let mut p = [0.0; OBS_DIM];
                p[0] = ::mpc_runtime::perception::PAD_DISTANCE;
                p
            }
        },
    };
    quote! {
        #place

        /// Puts `points` into the obstacle slots in order, each on every stage, and pads the
        /// rest ([`Input::padding`] at the current `x0`: set `x0` first). Returns how many were
        /// taken: at most `NOBS`, the rest of `points` is ignored.
        pub fn set_obstacles(&mut self, points: &[[f64; OBS_DIM]]) -> usize {
            let pad = Self::padding(&self.x0);
            for (j, slot) in self.obstacles.iter_mut().enumerate() {
                *slot = [points.get(j).copied().unwrap_or(pad); N + 1];
            }
            points.len().min(NOBS)
        }
    }
}

/// The `fk` items beside `sphere_centers` (which writes a flat `3 * NSPHERE` array): the centres
/// as points, at a state and at a stage of a solution.
pub(super) fn sphere_items() -> TokenStream {
    quote! {
        /// The collision spheres' centres at state `x`, one `[x, y, z]` each in the map frame
        /// (`sphere_centers` as points; in the order of `SPHERE_RADII`).
        pub fn sphere_points(x: &[f64; NX]) -> [[f64; 3]; NSPHERE] {
            let mut flat = [0.0; 3 * NSPHERE];
            sphere_centers(x, &mut flat);
            let mut points = [[0.0; 3]; NSPHERE];
            for (p, c) in points.iter_mut().zip(flat.chunks_exact(3)) {
                p.copy_from_slice(c);
            }
            points
        }

        /// [`sphere_points`] at stage `k` (`0..=N`) of a solution; `None` past the horizon.
        pub fn sphere_points_at(
            solution: &::mpc_runtime::solver::Solution,
            k: usize,
        ) -> Option<[[f64; 3]; NSPHERE]> {
            super::state_at(solution, k).map(sphere_points)
        }
    }
}
