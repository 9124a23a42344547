//! Sparse LDLᵀ factorisation of a symmetric positive definite matrix, for the bone-heat system
//! (docs/weights.md §"The linear system").
//!
//! Three steps, each the textbook one (Davis, "Direct Methods for Sparse Linear Systems", ch. 4):
//! 1. **Ordering.** Nested dissection on the matrix graph: a breadth-first level structure from a
//!    pseudo-peripheral vertex splits the graph at its middle level; both halves are ordered
//!    first, recursively, and the separating level last. On a surface mesh this keeps the fill
//!    of the factor near `O(n log n)`, where the natural vertex order can fill most of it.
//! 2. **Symbolic analysis.** The elimination tree and the number of entries of every column of
//!    `L`, from the pattern alone, so the numeric step allocates once.
//! 3. **Numeric factorisation**, row by row ("up-looking"): row `k` of `L` solves a sparse
//!    triangular system whose pattern is the set of elimination-tree paths from the entries of
//!    row `k` of `A`. `A = L D Lᵀ` with unit lower-triangular `L` and diagonal `D`; a pivot
//!    `D_kk` that is not clearly positive means the matrix is not positive definite.
//!
//! Everything is deterministic: the ordering depends only on the pattern and vertex numbering.

/// Why a matrix could not be factored.
#[derive(Debug, Clone, PartialEq)]
pub enum FactorError {
    /// An entry names a row or column outside the matrix.
    OutOfRange { row: usize, column: usize, n: usize },
    /// The pivot of (original) row `row` was `pivot`, not clearly positive: the matrix is
    /// singular or indefinite (for bone heat: a part of the mesh that no bone heats).
    NotPositiveDefinite { row: usize, pivot: f64 },
}

impl std::fmt::Display for FactorError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FactorError::OutOfRange { row, column, n } => {
                write!(f, "entry ({row}, {column}) lies outside the {n}×{n} matrix")
            }
            FactorError::NotPositiveDefinite { row, pivot } => write!(
                f,
                "the matrix is not positive definite (pivot {pivot:e} at row {row})"
            ),
        }
    }
}

/// A pivot at or below this fraction of its diagonal entry counts as zero: cancellation has
/// removed all but rounding noise, so the matrix is singular to working precision.
const PIVOT_TOLERANCE: f64 = 16.0 * f64::EPSILON;

/// Subgraphs at or below this size are not dissected further: their order hardly changes the fill.
const LEAF_SIZE: usize = 32;

/// `P A Pᵀ = L D Lᵀ`, ready to solve `A x = b` for any number of right-hand sides.
pub struct SparseLdl {
    /// `order[new] = old`: the fill-reducing permutation.
    order: Vec<u32>,
    /// Column `j` of the strictly lower part of `L`: rows `rows[starts[j]..starts[j + 1]]`
    /// (ascending) with values `values[...]`, in permuted numbering.
    starts: Vec<usize>,
    rows: Vec<u32>,
    values: Vec<f64>,
    diagonal: Vec<f64>,
}

impl SparseLdl {
    /// Factors the `n × n` symmetric matrix with the given diagonal and off-diagonal entries
    /// `(i, j, a_ij)`, each unordered pair listed once (repeated pairs add up).
    pub fn factor(
        diagonal: &[f64],
        off_diagonal: &[(u32, u32, f64)],
    ) -> Result<SparseLdl, FactorError> {
        let n = diagonal.len();
        let graph = SymmetricPattern::new(n, off_diagonal)?;
        let order = nested_dissection(&graph);
        let mut position = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            position[old as usize] = new as u32;
        }
        // Row k of the permuted lower triangle: the entries (i < k, a_ik) of the old row.
        let lower_rows: Vec<Vec<(u32, f64)>> = order
            .iter()
            .enumerate()
            .map(|(k, &old)| {
                graph
                    .neighbours(old as usize)
                    .filter_map(|(j, a)| {
                        let i = position[j as usize];
                        ((i as usize) < k).then_some((i, a))
                    })
                    .collect()
            })
            .collect();
        let (parent, counts) = symbolic(&lower_rows);
        let permuted_diagonal: Vec<f64> = order.iter().map(|&old| diagonal[old as usize]).collect();
        let mut ldl =
            numeric(&lower_rows, &permuted_diagonal, &parent, &counts).map_err(|(k, pivot)| {
                FactorError::NotPositiveDefinite {
                    row: order[k] as usize,
                    pivot,
                }
            })?;
        ldl.order = order;
        Ok(ldl)
    }

    pub fn len(&self) -> usize {
        self.diagonal.len()
    }

    pub fn is_empty(&self) -> bool {
        self.diagonal.is_empty()
    }

    /// Entries of the strictly lower part of `L` (the fill the ordering achieved).
    pub fn factor_entries(&self) -> usize {
        self.values.len()
    }

    /// Overwrites `b` (length `n`) with the solution of `A x = b`.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.len();
        assert_eq!(b.len(), n, "right-hand side of the wrong length");
        let mut x: Vec<f64> = self.order.iter().map(|&old| b[old as usize]).collect();
        // L y = P b, column by column.
        for j in 0..n {
            let xj = x[j];
            if xj != 0.0 {
                for p in self.starts[j]..self.starts[j + 1] {
                    x[self.rows[p] as usize] -= self.values[p] * xj;
                }
            }
        }
        for (xj, d) in x.iter_mut().zip(&self.diagonal) {
            *xj /= d;
        }
        // Lᵀ z = D⁻¹ y, from the last row up.
        for j in (0..n).rev() {
            let mut xj = x[j];
            for p in self.starts[j]..self.starts[j + 1] {
                xj -= self.values[p] * x[self.rows[p] as usize];
            }
            x[j] = xj;
        }
        for (new, &old) in self.order.iter().enumerate() {
            b[old as usize] = x[new];
        }
    }
}

/// The off-diagonal pattern of a symmetric matrix as adjacency lists (both directions).
struct SymmetricPattern {
    starts: Vec<usize>,
    columns: Vec<u32>,
    values: Vec<f64>,
}

impl SymmetricPattern {
    fn new(n: usize, entries: &[(u32, u32, f64)]) -> Result<SymmetricPattern, FactorError> {
        let mut degree = vec![0usize; n + 1];
        for &(i, j, _) in entries {
            let (iu, ju) = (i as usize, j as usize);
            if iu >= n || ju >= n {
                return Err(FactorError::OutOfRange {
                    row: iu,
                    column: ju,
                    n,
                });
            }
            if i != j {
                degree[iu] += 1;
                degree[ju] += 1;
            }
        }
        let mut starts = vec![0usize; n + 1];
        for v in 0..n {
            starts[v + 1] = starts[v] + degree[v];
        }
        let mut fill = starts.clone();
        let mut columns = vec![0u32; starts[n]];
        let mut values = vec![0.0; starts[n]];
        for &(i, j, a) in entries {
            if i == j {
                continue;
            }
            for (from, to) in [(i, j), (j, i)] {
                let slot = &mut fill[from as usize];
                columns[*slot] = to;
                values[*slot] = a;
                *slot += 1;
            }
        }
        Ok(SymmetricPattern {
            starts,
            columns,
            values,
        })
    }

    fn len(&self) -> usize {
        self.starts.len() - 1
    }

    fn neighbours(&self, v: usize) -> impl Iterator<Item = (u32, f64)> + '_ {
        let range = self.starts[v]..self.starts[v + 1];
        self.columns[range.clone()]
            .iter()
            .copied()
            .zip(self.values[range].iter().copied())
    }
}

/// The fill-reducing order (`order[new] = old`) by recursive level-structure dissection.
fn nested_dissection(graph: &SymmetricPattern) -> Vec<u32> {
    let n = graph.len();
    let mut dissection = Dissection {
        graph,
        part: vec![0; n],
        next_part: 1,
        depth: vec![u32::MAX; n],
        order: Vec::with_capacity(n),
    };
    // Parts to order, with the separators to emit after them: an explicit stack keeps deep
    // recursion off the call stack on long, thin meshes.
    let mut stack = vec![Task::Order((0..n as u32).collect(), 0)];
    while let Some(task) = stack.pop() {
        match task {
            Task::Emit(nodes) => dissection.order.extend(nodes),
            Task::Order(nodes, part) => dissection.split(nodes, part, &mut stack),
        }
    }
    dissection.order
}

enum Task {
    /// Order these nodes (all labelled with the part number).
    Order(Vec<u32>, u32),
    /// Append these nodes as they are.
    Emit(Vec<u32>),
}

struct Dissection<'a> {
    graph: &'a SymmetricPattern,
    /// The part each node belongs to while it waits to be ordered.
    part: Vec<u32>,
    next_part: u32,
    /// Scratch: breadth-first depth, `u32::MAX` when unvisited.
    depth: Vec<u32>,
    order: Vec<u32>,
}

impl Dissection<'_> {
    fn split(&mut self, nodes: Vec<u32>, part: u32, stack: &mut Vec<Task>) {
        if nodes.len() <= LEAF_SIZE {
            self.order.extend(nodes);
            return;
        }
        let Some(&first) = nodes.first() else {
            return;
        };
        let mut levels = self.levels(first, part);
        let reached: usize = levels.iter().map(Vec::len).sum();
        if reached < nodes.len() {
            // Disconnected: order the component reached, then the rest, independently.
            let rest_part = self.new_part();
            let rest: Vec<u32> = nodes
                .into_iter()
                .filter(|&v| self.depth[v as usize] == u32::MAX)
                .collect();
            for &v in &rest {
                self.part[v as usize] = rest_part;
            }
            self.clear_depth(&levels);
            let component: Vec<u32> = levels.concat();
            stack.push(Task::Order(rest, rest_part));
            stack.push(Task::Order(component, part));
            return;
        }
        // A pseudo-peripheral start: restart from the far end while the structure deepens.
        for _ in 0..4 {
            let far = self.lowest_degree(levels.last().map_or(&[][..], Vec::as_slice), first);
            self.clear_depth(&levels);
            let deeper = self.levels(far, part);
            if deeper.len() <= levels.len() {
                self.clear_depth(&deeper);
                break;
            }
            levels = deeper;
        }
        self.clear_depth(&levels);
        if levels.len() < 3 {
            // Too shallow to split (a near-clique): no level separates two non-empty halves.
            self.order.extend(levels.concat());
            return;
        }
        // The middle level by node count, kept off both ends so both halves are non-empty.
        let half = nodes.len() / 2;
        let mut seen = 0;
        let mut middle = 1;
        for (m, level) in levels.iter().enumerate() {
            if seen + level.len() > half {
                middle = m;
                break;
            }
            seen += level.len();
        }
        let middle = middle.clamp(1, levels.len() - 2);
        let before: Vec<u32> = levels[..middle].concat();
        let after: Vec<u32> = levels[middle + 1..].concat();
        let separator = std::mem::take(&mut levels[middle]);
        let (part_before, part_after) = (self.new_part(), self.new_part());
        for &v in &before {
            self.part[v as usize] = part_before;
        }
        for &v in &after {
            self.part[v as usize] = part_after;
        }
        for &v in &separator {
            self.part[v as usize] = u32::MAX;
        }
        // Popped in reverse: `before`, then `after`, then the separator.
        stack.push(Task::Emit(separator));
        stack.push(Task::Order(after, part_after));
        stack.push(Task::Order(before, part_before));
    }

    fn new_part(&mut self) -> u32 {
        self.next_part += 1;
        self.next_part
    }

    /// Breadth-first levels from `root` within `part`; leaves `depth` set for the nodes reached.
    fn levels(&mut self, root: u32, part: u32) -> Vec<Vec<u32>> {
        let mut levels = vec![vec![root]];
        self.depth[root as usize] = 0;
        loop {
            let depth = levels.len() as u32;
            let mut next = Vec::new();
            for &v in levels.last().map_or(&[][..], Vec::as_slice) {
                for (w, _) in self.graph.neighbours(v as usize) {
                    let wi = w as usize;
                    if self.part[wi] == part && self.depth[wi] == u32::MAX {
                        self.depth[wi] = depth;
                        next.push(w);
                    }
                }
            }
            if next.is_empty() {
                return levels;
            }
            levels.push(next);
        }
    }

    fn clear_depth(&mut self, levels: &[Vec<u32>]) {
        for &v in levels.iter().flatten() {
            self.depth[v as usize] = u32::MAX;
        }
    }

    /// The node of `candidates` with the fewest neighbours (ties: the first), `fallback` if none.
    fn lowest_degree(&self, candidates: &[u32], fallback: u32) -> u32 {
        candidates
            .iter()
            .copied()
            .min_by_key(|&v| self.graph.starts[v as usize + 1] - self.graph.starts[v as usize])
            .unwrap_or(fallback)
    }
}

/// The elimination tree (`parent[k]`, `u32::MAX` for a root) and the entry count of every
/// column of `L`, from the lower-triangle rows of the permuted matrix.
fn symbolic(lower_rows: &[Vec<(u32, f64)>]) -> (Vec<u32>, Vec<usize>) {
    let n = lower_rows.len();
    let mut parent = vec![u32::MAX; n];
    let mut counts = vec![0usize; n];
    let mut visited = vec![u32::MAX; n];
    for (k, row) in lower_rows.iter().enumerate() {
        visited[k] = k as u32;
        // Row k of L has an entry in every column on the tree paths from row k's entries of A
        // up to k: walk each path until it meets one already walked for this row.
        for &(i, _) in row {
            let mut i = i as usize;
            while visited[i] != k as u32 {
                if parent[i] == u32::MAX {
                    parent[i] = k as u32;
                }
                counts[i] += 1;
                visited[i] = k as u32;
                i = parent[i] as usize;
            }
        }
    }
    (parent, counts)
}

/// The numeric up-looking factorisation; `Err((k, pivot))` at the first pivot that is not
/// clearly positive.
fn numeric(
    lower_rows: &[Vec<(u32, f64)>],
    diagonal: &[f64],
    parent: &[u32],
    counts: &[usize],
) -> Result<SparseLdl, (usize, f64)> {
    let n = lower_rows.len();
    let mut starts = vec![0usize; n + 1];
    for j in 0..n {
        starts[j + 1] = starts[j] + counts[j];
    }
    let mut rows = vec![0u32; starts[n]];
    let mut values = vec![0.0; starts[n]];
    let mut filled = vec![0usize; n];
    let mut d = vec![0.0; n];
    // Scratch: the dense row being eliminated, the row's pattern in topological order, and
    // which nodes the pattern already holds.
    let mut y = vec![0.0; n];
    let mut pattern = vec![0u32; n];
    let mut visited = vec![u32::MAX; n];
    let mut path = Vec::new();
    for k in 0..n {
        visited[k] = k as u32;
        let mut top = n;
        for &(i, a) in &lower_rows[k] {
            y[i as usize] += a;
            let mut i = i as usize;
            path.clear();
            while visited[i] != k as u32 {
                path.push(i as u32);
                visited[i] = k as u32;
                i = parent[i] as usize;
            }
            // Each path is pushed so that ancestors come after descendants.
            for &v in path.iter().rev() {
                top -= 1;
                pattern[top] = v;
            }
        }
        let mut dk = diagonal[k];
        for &i in &pattern[top..n] {
            let i = i as usize;
            let yi = std::mem::take(&mut y[i]);
            for p in starts[i]..starts[i] + filled[i] {
                y[rows[p] as usize] -= values[p] * yi;
            }
            let l_ki = yi / d[i];
            dk -= l_ki * yi;
            let p = starts[i] + filled[i];
            rows[p] = k as u32;
            values[p] = l_ki;
            filled[i] += 1;
        }
        if !(dk > PIVOT_TOLERANCE * diagonal[k].abs()) || !dk.is_finite() {
            return Err((k, dk));
        }
        d[k] = dk;
    }
    Ok(SparseLdl {
        order: Vec::new(),
        starts,
        rows,
        values,
        diagonal: d,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dense reference: `A x` for the symmetric matrix given as diagonal plus pairs.
    fn multiply(diagonal: &[f64], pairs: &[(u32, u32, f64)], x: &[f64]) -> Vec<f64> {
        let mut y: Vec<f64> = diagonal.iter().zip(x).map(|(d, x)| d * x).collect();
        for &(i, j, a) in pairs {
            y[i as usize] += a * x[j as usize];
            y[j as usize] += a * x[i as usize];
        }
        y
    }

    /// The 5-point Laplacian of an `w × h` grid plus `shift` on the diagonal (SPD for shift > 0).
    fn grid(w: u32, h: u32, shift: f64) -> (Vec<f64>, Vec<(u32, u32, f64)>) {
        let id = |x: u32, y: u32| y * w + x;
        let mut diagonal = vec![shift; (w * h) as usize];
        let mut pairs = Vec::new();
        for y in 0..h {
            for x in 0..w {
                for (nx, ny) in [(x + 1, y), (x, y + 1)] {
                    if nx < w && ny < h {
                        pairs.push((id(x, y), id(nx, ny), -1.0));
                        diagonal[id(x, y) as usize] += 1.0;
                        diagonal[id(nx, ny) as usize] += 1.0;
                    }
                }
            }
        }
        (diagonal, pairs)
    }

    #[test]
    fn tridiagonal_system_matches_the_hand_solution() {
        // [2 -1 0; -1 2 -1; 0 -1 2] x = [1 0 0] has x = [3/4, 1/2, 1/4].
        let ldl = SparseLdl::factor(&[2.0, 2.0, 2.0], &[(0, 1, -1.0), (1, 2, -1.0)]).unwrap();
        let mut x = [1.0, 0.0, 0.0];
        ldl.solve_in_place(&mut x);
        for (got, want) in x.iter().zip([0.75, 0.5, 0.25]) {
            assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        }
    }

    #[test]
    fn grid_solution_reproduces_the_right_hand_side() {
        // Larger than a leaf, so the dissection runs several levels deep.
        let (diagonal, pairs) = grid(40, 30, 1e-3);
        let ldl = SparseLdl::factor(&diagonal, &pairs).unwrap();
        let b: Vec<f64> = (0..diagonal.len())
            .map(|i| ((i * 7919) % 13) as f64 - 6.0)
            .collect();
        let mut x = b.clone();
        ldl.solve_in_place(&mut x);
        let ax = multiply(&diagonal, &pairs, &x);
        let worst = ax
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "residual {worst}");
    }

    #[test]
    fn dissection_orders_every_node_once_and_limits_fill() {
        let (diagonal, pairs) = grid(60, 60, 1.0);
        let graph = SymmetricPattern::new(diagonal.len(), &pairs).unwrap();
        let mut order = nested_dissection(&graph);
        let ldl = SparseLdl::factor(&diagonal, &pairs).unwrap();
        order.sort_unstable();
        assert!(order.iter().enumerate().all(|(i, &v)| v as usize == i));
        // The natural (banded) order fills 60 entries per column, n·60 = 216 000 in all;
        // nested dissection of a 2-D grid needs O(n log n), far less.
        assert!(
            ldl.factor_entries() < 120_000,
            "{} entries",
            ldl.factor_entries()
        );
    }

    #[test]
    fn disconnected_blocks_are_solved_independently() {
        // Two separate 2x2 blocks [2 -1; -1 2]: x = A⁻¹ [1, 0] = [2/3, 1/3] in each.
        let ldl = SparseLdl::factor(&[2.0; 4], &[(0, 1, -1.0), (2, 3, -1.0)]).unwrap();
        let mut x = [1.0, 0.0, 1.0, 0.0];
        ldl.solve_in_place(&mut x);
        for (got, want) in x.iter().zip([2.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0]) {
            assert!((got - want).abs() < 1e-15);
        }
    }

    #[test]
    fn singular_and_indefinite_matrices_are_refused() {
        // A graph Laplacian alone has the constants in its null space.
        let singular = SparseLdl::factor(&[1.0, 1.0], &[(0, 1, -1.0)]);
        assert!(matches!(
            singular,
            Err(FactorError::NotPositiveDefinite { .. })
        ));
        let indefinite = SparseLdl::factor(&[1.0, 1.0], &[(0, 1, -2.0)]);
        assert!(matches!(
            indefinite,
            Err(FactorError::NotPositiveDefinite { .. })
        ));
        let outside = SparseLdl::factor(&[1.0], &[(0, 3, 1.0)]);
        assert!(matches!(outside, Err(FactorError::OutOfRange { .. })));
    }
}
