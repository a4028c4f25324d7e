//! The self-collision rows of a stage: for each declared pair of collision spheres
//! ([`mpc_spec::Kinematics::self_pairs`]), the discrete-time CBF row
//! `h(next) - decay * h(now)` of the pair's barrier
//! `h = |c_a - c_b|^2 - (r_a + r_b + margin)^2`, in the same squared form as the obstacle rows.

use crate::sym::{Graph, Id};

/// One soft row per pair `(a, b)` of `pairs` (sphere indices into `radii`, `now` and `next`):
/// `h(next) - decay * h(now)`, with `h(c) = |c_a - c_b|^2 - (r_a + r_b + margin)^2`, the centres
/// `now` at the stage's state and `next` after its dynamics step (map frame, m). `margin` and
/// `decay` are nodes (constants, or run-time tuning data); `decay` is `1 - gamma`.
///
/// The rows follow the order of `pairs`.
pub fn self_rows(
    g: &mut Graph,
    pairs: &[(usize, usize)],
    radii: &[f64],
    margin: Id,
    now: &[[Id; 3]],
    next: &[[Id; 3]],
    decay: Id,
) -> Vec<Id> {
    pairs
        .iter()
        .map(|&(a, b)| {
            // (r_a + r_b + margin)^2: one node for both barriers.
            let radii_sum = g.constant(radii[a] + radii[b]);
            let reach = g.add(radii_sum, margin);
            let reach2 = g.square(reach);
            let h_now = pair_barrier(g, &now[a], &now[b], reach2);
            let h_next = pair_barrier(g, &next[a], &next[b], reach2);
            let scaled = g.mul(decay, h_now);
            g.sub(h_next, scaled)
        })
        .collect()
}

/// `|p - q|^2 - r2`: the obstacle rows' barrier, in space.
fn pair_barrier(g: &mut Graph, p: &[Id; 3], q: &[Id; 3], r2: Id) -> Id {
    crate::ocp::barrier(g, p, q, r2, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sym::{Arg, Input};

    /// The rows evaluated by the graph are the barrier written out in plain f64 arithmetic, for
    /// three spheres, two pairs, a constant and an input margin and decay.
    #[test]
    fn self_rows_are_the_pair_barriers() {
        let radii = [0.07, 0.15, 0.1];
        let now = [[0.2, -0.1, 0.6], [-0.06, 0.0, 0.55], [0.0, 0.0, 0.1]];
        let next = [[0.1, -0.05, 0.58], [-0.06, 0.0, 0.55], [0.02, 0.01, 0.1]];
        let pairs = [(0, 1), (0, 2)];
        for (margin, decay) in [(0.02, 0.7), (0.0, 1.0), (0.05, 0.4)] {
            let mut g = Graph::new();
            // Every coordinate an input of W (now 0..9, next 9..18), the margin P[0], the decay P[1].
            let mut at = 0;
            let mut centres = |g: &mut Graph| -> Vec<[Id; 3]> {
                (0..3)
                    .map(|_| {
                        let c = [0, 1, 2].map(|k| g.input(Arg::W, at + k));
                        at += 3;
                        c
                    })
                    .collect()
            };
            let (now_ids, next_ids) = (centres(&mut g), centres(&mut g));
            let m = g.input(Arg::P, 0);
            let d = g.input(Arg::P, 1);
            let rows = self_rows(&mut g, &pairs, &radii, m, &now_ids, &next_ids, d);
            assert_eq!(rows.len(), pairs.len());
            let w: Vec<f64> = now.iter().chain(&next).flatten().copied().collect();
            let input = |i: Input| match i.arg {
                Arg::W => w[i.index as usize],
                Arg::P => [margin, decay][i.index as usize],
                _ => f64::NAN,
            };
            let values = g.eval(&rows, &input);
            for (k, &(a, b)) in pairs.iter().enumerate() {
                let h = |c: &[[f64; 3]; 3]| {
                    let d2: f64 = (0..3).map(|i| (c[a][i] - c[b][i]).powi(2)).sum();
                    d2 - (radii[a] + radii[b] + margin).powi(2)
                };
                let expected = h(&next) - decay * h(&now);
                assert!(
                    (values[k] - expected).abs() <= 1e-12 * expected.abs().max(1.0),
                    "pair {a}-{b}, margin {margin}, decay {decay}: graph {} vs {expected}",
                    values[k]
                );
            }
        }
        // Constant margin and decay fold into the same values.
        let mut g = Graph::new();
        let ids = |g: &mut Graph, c: &[[f64; 3]; 3]| -> Vec<[Id; 3]> {
            c.iter().map(|p| p.map(|v| g.constant(v))).collect()
        };
        let (now_ids, next_ids) = (ids(&mut g, &now), ids(&mut g, &next));
        let (m, d) = (g.constant(0.02), g.constant(0.7));
        let rows = self_rows(&mut g, &pairs, &radii, m, &now_ids, &next_ids, d);
        let values = g.eval(&rows, &|_| f64::NAN);
        let d01 = |c: &[[f64; 3]; 3]| (0..3).map(|i| (c[0][i] - c[1][i]).powi(2)).sum::<f64>();
        let r2 = (0.07f64 + 0.15 + 0.02).powi(2);
        let expected = (d01(&next) - r2) - 0.7 * (d01(&now) - r2);
        assert!((values[0] - expected).abs() <= 1e-12, "{} vs {expected}", values[0]);
    }
}
