//! The linear system of bone heat, factored once and solved for every bone.
//!
//! `(-Δ + H) w_i = H p_i` with `-Δ = M⁻¹ L` is multiplied through by the area matrix `M`, which
//! makes it symmetric: `(L + M H) w_i = M H p_i` (docs/weights.md, eq. 3). `L` is a sum of
//! per-triangle stiffness matrices, each positive semi-definite even where an edge weight is
//! negative (laplacian.rs keeps it so on slivers), with only the constants in its null space
//! on a connected mesh; adding `M H ≥ 0`, non-zero somewhere on every component, makes the
//! matrix positive definite. So it is factored by sparse Cholesky (`cholesky.rs`) once,
//! and the right-hand sides of all bones are solved together against that one factor.

use super::cholesky::SparseLdl;
use super::laplacian::CotangentLaplacian;
use std::time::{Duration, Instant};

/// Why the system could not be solved.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveFailure {
    /// Cholesky found the matrix not positive definite, or an entry outside it (the message).
    Factorisation(String),
}

/// The solution: `weights[v * bones + b]` is `w_b` at vertex `v`, not yet clamped.
pub struct Solution {
    pub weights: Vec<f64>,
    pub factorisation: Duration,
    pub solves: Duration,
}

/// Solves `(L + diag(mh)) w_b = diag(mh) p_b` for every bone `b`, where `mh[v] = M_vv H_vv`
/// and `sources[v]` lists `(bone, p_b(v))` (the non-zero entries of the `p` vectors).
pub fn solve(
    laplacian: &CotangentLaplacian,
    mh: &[f64],
    sources: &[Vec<(usize, f64)>],
    bones: usize,
) -> Result<Solution, SolveFailure> {
    let n = mh.len();
    let start = Instant::now();
    let mut diagonal = mh.to_vec();
    let mut off_diagonal = Vec::with_capacity(laplacian.edges.len());
    for &(i, j, w) in &laplacian.edges {
        diagonal[i as usize] += w;
        diagonal[j as usize] += w;
        off_diagonal.push((i, j, -w));
    }
    let ldl = SparseLdl::factor(&diagonal, &off_diagonal)
        .map_err(|e| SolveFailure::Factorisation(e.to_string()))?;
    let factorisation = start.elapsed();

    let start = Instant::now();
    // One right-hand side per bone, solved against the one factor.
    let mut rhs = vec![vec![0.0; n]; bones];
    for (v, list) in sources.iter().enumerate() {
        for &(b, p) in list {
            rhs[b][v] = mh[v] * p;
        }
    }
    let mut weights = vec![0.0; n * bones];
    for (b, column) in rhs.iter_mut().enumerate() {
        ldl.solve_in_place(column);
        for (v, &w) in column.iter().enumerate() {
            weights[v * bones + b] = w;
        }
    }
    Ok(Solution {
        weights,
        factorisation,
        solves: start.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_graph_heat_matches_the_hand_solution() {
        // Three vertices in a chain with unit edge weights and unit M H at the two ends, the
        // left end a source of bone 0, the right one of bone 1:
        // [2 -1 0; -1 2 -1; 0 -1 2] w0 = [1 0 0] gives w0 = [3/4, 1/2, 1/4].
        let laplacian = CotangentLaplacian {
            edges: vec![(0, 1, 1.0), (1, 2, 1.0)],
            areas: vec![1.0; 3],
            degenerate_triangles: vec![],
        };
        let mh = [1.0, 0.0, 1.0];
        let sources = vec![vec![(0, 1.0)], vec![], vec![(1, 1.0)]];
        let s = solve(&laplacian, &mh, &sources, 2).unwrap();
        let expect = [0.75, 0.25, 0.5, 0.5, 0.25, 0.75];
        for (got, want) in s.weights.iter().zip(expect) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    #[test]
    fn component_without_heat_fails_to_factor() {
        // No H anywhere: L alone is singular (constants are in its null space).
        let laplacian = CotangentLaplacian {
            edges: vec![(0, 1, 1.0)],
            areas: vec![1.0; 2],
            degenerate_triangles: vec![],
        };
        let r = solve(&laplacian, &[0.0, 0.0], &[vec![], vec![]], 1);
        assert!(matches!(r, Err(SolveFailure::Factorisation(_))));
    }
}
