//! Surface nets: polygonises the zero set of a sampled field (negative inside) into a closed,
//! outward-facing triangle mesh.
//!
//! One vertex per grid cell whose corners change sign, at the mean of the cell's edge crossings,
//! then moved onto the surface by two Newton steps along the field's gradient (kept inside its
//! cell). One quad per grid edge whose ends change sign, joining the four cells around that edge,
//! wound counter-clockwise seen from the outside (the side where the field is positive), split
//! into two triangles along its shorter diagonal.
//!
//! The result is watertight and consistently oriented whenever no cell face shows the ambiguous
//! checkerboard sign pattern (two diagonally opposite corners inside, the other two outside) and
//! no cell has two separate inside or outside corner groups: then every mesh edge borders exactly
//! two quads and every vertex has a single fan around it. A smooth field whose features are a few
//! cells wide never shows these patterns; `polygonise` checks and reports them rather than
//! emitting a broken mesh.

use glam::DVec3;

/// A regular grid of sample points: point (i, j, k) sits at `origin + cell (i, j, k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    pub origin: DVec3,
    pub cell: f64,
    pub dims: [usize; 3],
}

impl Grid {
    /// The smallest grid of spacing `cell` that holds `lo..hi` with `padding` cells to spare.
    pub fn covering(lo: DVec3, hi: DVec3, cell: f64, padding: usize) -> Grid {
        let pad = cell * padding as f64;
        let origin = lo - DVec3::splat(pad);
        let extent = hi - lo + DVec3::splat(2.0 * pad);
        let n = |e: f64| (e / cell).ceil() as usize + 1;
        Grid {
            origin,
            cell,
            dims: [n(extent.x), n(extent.y), n(extent.z)],
        }
    }

    pub fn point(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + self.cell * DVec3::new(i as f64, j as f64, k as f64)
    }

    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    pub fn len(&self) -> usize {
        self.dims.iter().product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Positions and counter-clockwise (seen from outside) triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Adds `other`'s triangles as a further piece (its vertices after these).
    pub fn append(&mut self, other: &TriangleMesh) {
        let first = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|v| v + first)));
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PolygoniseError {
    #[error("{found} samples for a {dims:?} grid")]
    SampleCount { found: usize, dims: [usize; 3] },
    #[error("the surface reaches the grid's boundary at sample {0:?}: grow the grid")]
    TouchesBoundary([usize; 3]),
    #[error(
        "cell {0:?} has an ambiguous sign pattern, so the mesh would not be a manifold: \
         sample finer or smooth the field"
    )]
    Ambiguous([usize; 3]),
    #[error("the field has no surface in the grid")]
    Empty,
}

/// Corner offsets of a cell, bit c of a corner mask = corner c (a row per z layer).
#[rustfmt::skip]
const CORNERS: [[usize; 3]; 8] = [
    [0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0],
    [0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1],
];

/// The 12 cell edges as corner pairs: along x, along y, along z.
#[rustfmt::skip]
const EDGES: [[usize; 2]; 12] = [
    [0, 1], [2, 3], [4, 5], [6, 7],
    [0, 2], [1, 3], [4, 6], [5, 7],
    [0, 4], [1, 5], [2, 6], [3, 7],
];

/// Polygonises `samples` (laid out as `Grid::index`), refining vertices with `field` (the function
/// the samples came from).
pub fn polygonise(
    grid: &Grid,
    samples: &[f64],
    field: &dyn Fn(DVec3) -> f64,
) -> Result<TriangleMesh, PolygoniseError> {
    if samples.len() != grid.len() {
        return Err(PolygoniseError::SampleCount {
            found: samples.len(),
            dims: grid.dims,
        });
    }
    let [nx, ny, nz] = grid.dims;
    if nx < 2 || ny < 2 || nz < 2 {
        return Err(PolygoniseError::Empty);
    }
    let inside = |i: usize, j: usize, k: usize| samples[grid.index(i, j, k)] < 0.0;
    check_boundary(grid, &inside)?;

    // Cell vertices, numbered in cell order (x fastest).
    let (cx, cy) = (nx - 1, ny - 1);
    let cell_index = |i: usize, j: usize, k: usize| i + cx * (j + cy * k);
    let mut cell_vertex = vec![u32::MAX; cx * cy * (nz - 1)];
    let mut positions = Vec::new();
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let mut mask = 0u8;
                let mut value = [0.0; 8];
                for (c, o) in CORNERS.iter().enumerate() {
                    value[c] = samples[grid.index(i + o[0], j + o[1], k + o[2])];
                    if value[c] < 0.0 {
                        mask |= 1 << c;
                    }
                }
                if mask == 0 || mask == 0xff {
                    continue;
                }
                if !is_unambiguous(mask) {
                    return Err(PolygoniseError::Ambiguous([i, j, k]));
                }
                let lo = grid.point(i, j, k);
                let mut sum = DVec3::ZERO;
                let mut crossings = 0.0;
                for [a, b] in EDGES {
                    if (mask >> a & 1) != (mask >> b & 1) {
                        let t = value[a] / (value[a] - value[b]);
                        let pa = DVec3::from_array(CORNERS[a].map(|c| c as f64));
                        let pb = DVec3::from_array(CORNERS[b].map(|c| c as f64));
                        sum += pa + t * (pb - pa);
                        crossings += 1.0;
                    }
                }
                let start = lo + grid.cell * (sum / crossings);
                let p = project(start, lo, grid.cell, field);
                cell_vertex[cell_index(i, j, k)] = positions.len() as u32;
                positions.push(p);
            }
        }
    }
    if positions.is_empty() {
        return Err(PolygoniseError::Empty);
    }

    // One quad per sign-changing grid edge. For an edge along axis `a` from point q to q + e_a,
    // the four cells around it are q - e_b - e_c, q - e_c, q, q - e_b, with (a, b, c) cyclic:
    // in that order they wind counter-clockwise seen from +a.
    let mut triangles = Vec::with_capacity(positions.len() * 2);
    // Edges on the grid's boundary faces never change sign (the boundary is all outside), so the
    // four cells around every sign-changing edge exist.
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let here = inside(i, j, k);
                for axis in 0..3 {
                    let q = [i, j, k];
                    let mut next = q;
                    next[axis] += 1;
                    if next[axis] >= grid.dims[axis] {
                        continue;
                    }
                    if here == inside(next[0], next[1], next[2]) {
                        continue;
                    }
                    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
                    let at = |db: usize, dc: usize| {
                        let mut cell = q;
                        cell[b] -= db;
                        cell[c] -= dc;
                        cell_vertex[cell_index(cell[0], cell[1], cell[2])]
                    };
                    let mut quad = [at(1, 1), at(0, 1), at(0, 0), at(1, 0)];
                    // Inside at q: the outside lies toward +a, so this winding faces out.
                    if !here {
                        quad.reverse();
                    }
                    push_quad(&mut triangles, &positions, quad);
                }
            }
        }
    }
    Ok(TriangleMesh {
        positions,
        triangles,
    })
}

fn check_boundary(
    grid: &Grid,
    inside: &dyn Fn(usize, usize, usize) -> bool,
) -> Result<(), PolygoniseError> {
    let [nx, ny, nz] = grid.dims;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let on_boundary =
                    i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
                if on_boundary && inside(i, j, k) {
                    return Err(PolygoniseError::TouchesBoundary([i, j, k]));
                }
            }
        }
    }
    Ok(())
}

/// True when the inside corners form one edge-connected group, the outside corners too, and no
/// face shows the checkerboard pattern. Those are the cells whose dual vertex has a single fan.
fn is_unambiguous(mask: u8) -> bool {
    const FACES: [[usize; 4]; 6] = [
        [0, 1, 3, 2],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 3, 7, 5],
    ];
    let bit = |c: usize| mask >> c & 1;
    for f in FACES {
        // Around the face: a checkerboard alternates at every step.
        if bit(f[0]) == bit(f[2]) && bit(f[1]) == bit(f[3]) && bit(f[0]) != bit(f[1]) {
            return false;
        }
    }
    components(mask) == 1 && components(!mask) == 1
}

/// Edge-connected groups among the corners set in `mask`.
fn components(mask: u8) -> usize {
    let mut seen = 0u8;
    let mut groups = 0;
    for start in 0..8 {
        if mask >> start & 1 == 0 || seen >> start & 1 == 1 {
            continue;
        }
        groups += 1;
        let mut stack = vec![start];
        seen |= 1 << start;
        while let Some(c) = stack.pop() {
            for [a, b] in EDGES {
                let other = if a == c {
                    b
                } else if b == c {
                    a
                } else {
                    continue;
                };
                if mask >> other & 1 == 1 && seen >> other & 1 == 0 {
                    seen |= 1 << other;
                    stack.push(other);
                }
            }
        }
    }
    groups
}

/// Two Newton steps toward the zero set along the gradient, each kept inside the cell (shrunk by
/// a thousandth of its size, so that vertices of different cells never coincide).
fn project(start: DVec3, lo: DVec3, cell: f64, field: &dyn Fn(DVec3) -> f64) -> DVec3 {
    let inset = cell * 1e-3;
    let (min, max) = (lo + DVec3::splat(inset), lo + DVec3::splat(cell - inset));
    let eps = cell * 1e-3;
    let mut p = start.clamp(min, max);
    for _ in 0..2 {
        let f = field(p);
        let g = DVec3::new(
            field(p + DVec3::X * eps) - field(p - DVec3::X * eps),
            field(p + DVec3::Y * eps) - field(p - DVec3::Y * eps),
            field(p + DVec3::Z * eps) - field(p - DVec3::Z * eps),
        ) / (2.0 * eps);
        let g2 = g.length_squared();
        if g2 < 1e-12 {
            break;
        }
        p = (p - g * (f / g2)).clamp(min, max);
    }
    p
}

/// Splits a planar-ish quad along its shorter diagonal; both halves keep the quad's winding.
fn push_quad(triangles: &mut Vec<[u32; 3]>, positions: &[DVec3], [a, b, c, d]: [u32; 4]) {
    let p = |v: u32| positions[v as usize];
    if p(a).distance_squared(p(c)) <= p(b).distance_squared(p(d)) {
        triangles.push([a, b, c]);
        triangles.push([a, c, d]);
    } else {
        triangles.push([a, b, d]);
        triangles.push([b, c, d]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere_mesh(radius: f64, cell: f64) -> TriangleMesh {
        let field = move |p: DVec3| p.length() - radius;
        let grid = Grid::covering(DVec3::splat(-radius), DVec3::splat(radius), cell, 2);
        let samples: Vec<f64> = (0..grid.dims[2])
            .flat_map(|k| {
                (0..grid.dims[1]).flat_map(move |j| (0..grid.dims[0]).map(move |i| (i, j, k)))
            })
            .map(|(i, j, k)| field(grid.point(i, j, k)))
            .collect();
        polygonise(&grid, &samples, &field).unwrap()
    }

    #[test]
    fn sphere_vertices_lie_on_the_sphere() {
        let mesh = sphere_mesh(1.0, 0.1);
        // Exact up to the cell inset (a thousandth of a cell per axis) where the sphere passes
        // through a grid point and the vertex is held just inside its cell.
        let inset = 0.1e-3 * 3f64.sqrt();
        for p in &mesh.positions {
            assert!((p.length() - 1.0).abs() <= inset + 1e-9, "{p}");
        }
    }

    #[test]
    fn sphere_triangles_face_outward() {
        let mesh = sphere_mesh(1.0, 0.1);
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            let n = (b - a).cross(c - a);
            assert!(n.dot(a + b + c) > 0.0, "{t:?} faces inward");
        }
    }

    #[test]
    fn checkerboard_face_is_ambiguous_and_single_corner_is_not() {
        assert!(!is_unambiguous(0b0000_1001)); // corners 0 and 3: a face diagonal
        assert!(!is_unambiguous(0b1000_0001)); // corners 0 and 7: the body diagonal
        assert!(is_unambiguous(0b0000_0001));
        assert!(is_unambiguous(0b0000_1111)); // a half cube
    }

    #[test]
    fn surface_touching_the_boundary_is_an_error() {
        let grid = Grid {
            origin: DVec3::ZERO,
            cell: 1.0,
            dims: [3, 3, 3],
        };
        let samples = vec![-1.0; 27];
        assert_eq!(
            polygonise(&grid, &samples, &|_| -1.0),
            Err(PolygoniseError::TouchesBoundary([0, 0, 0]))
        );
    }
}
