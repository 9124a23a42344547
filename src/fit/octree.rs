//! The adaptive signed distance field: an octree over the unit cube whose leaves interpolate
//! trilinearly between exact distances at their 8 corners (docs/rigging.md, "Distance field").
//!
//! A cell is split while the interpolation misses the exact distance by more than τ at any of
//! the 19 non-corner points of its 3×3×3 lattice. Those 19 points are the corners of its
//! children, so no exact distance is ever computed twice: every point lives on one integer
//! lattice at the finest resolution, keyed in a hash map, and neighbouring cells share theirs.
//! The tree grows one level at a time; each level's new points are evaluated in parallel, and
//! the result does not depend on the thread count.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use glam::DVec3;

use super::field::SignedDistance;
use super::surface::{Known, SurfaceDistance};

/// Offsets of the 8 corners of a cell: corner `c` at `(c & 1, c >> 1 & 1, c >> 2 & 1)`, the
/// order of the children and of the corner values.
const CORNERS: [[u32; 3]; 8] = {
    let mut corners = [[0; 3]; 8];
    let mut c = 0;
    while c < 8 {
        corners[c] = [c as u32 & 1, (c as u32 >> 1) & 1, (c as u32 >> 2) & 1];
        c += 1;
    }
    corners
};

/// Most levels a lattice key can hold (21 bits per axis).
pub const DEPTH_LIMIT: u32 = 19;

/// How the field is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OctreeOptions {
    /// Largest interpolation error a leaf may have at its lattice points (unit frame).
    pub tolerance: f64,
    /// Deepest level; the root is level 0, a level-`d` cell has side `2^-d`.
    pub max_depth: u32,
    /// Threads evaluating exact distances (1 runs everything on the caller's thread).
    pub threads: usize,
}

impl Default for OctreeOptions {
    fn default() -> Self {
        OctreeOptions {
            tolerance: 0.003,
            max_depth: 10,
            threads: 2,
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    /// Index of the first of 8 consecutive children (ordered as [`CORNERS`]); 0 for a leaf.
    children: u32,
    /// Exact signed distances at the corners, ordered as [`CORNERS`].
    corners: [f64; 8],
    /// The nearest triangle of each corner, for the next level's searches.
    triangles: [u32; 8],
}

/// What the build did, for `-v` and the benchmark.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OctreeFigures {
    pub cells: usize,
    pub leaves: usize,
    /// Deepest level reached.
    pub depth: u32,
    /// Exact distance evaluations (one per distinct lattice point).
    pub exact_evaluations: usize,
    /// Of those, the ones whose sign needed a winding number.
    pub winding_evaluations: usize,
    /// Cells left unsplit because they lie wholly outside the mesh.
    pub pruned_outside: usize,
}

/// The field. Queries outside the unit cube clamp to it and add the way back.
#[derive(Clone, Debug)]
pub struct OctreeField {
    nodes: Vec<Node>,
    /// Every exact evaluation, as (point, signed distance), in lattice order.
    points: Vec<(DVec3, f64)>,
    figures: OctreeFigures,
}

/// A cell waiting for its split test: its node and its lowest corner on the finest lattice.
#[derive(Clone, Copy, Debug)]
struct Cell {
    node: u32,
    lo: [u32; 3],
}

/// Per lattice point: the signed distance and the nearest triangle.
type LatticeValues = HashMap<u64, (f64, u32), BuildHasherDefault<LatticeHasher>>;

/// The field while it grows: the nodes so far, every lattice point's value, the figures.
struct Builder<'s> {
    surface: &'s SurfaceDistance,
    threads: usize,
    tolerance: f64,
    /// Lattice units per unit length: the half-cell of the deepest level is one unit.
    resolution: u32,
    nodes: Vec<Node>,
    values: LatticeValues,
    figures: OctreeFigures,
}

impl Builder<'_> {
    fn to_point(&self, k: [u32; 3]) -> DVec3 {
        DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) / self.resolution as f64
    }

    /// Evaluates the unit cube's 8 corners into the root node, the first cell to test.
    fn root(&mut self) -> Cell {
        let mut root = Node {
            children: 0,
            corners: [0.0; 8],
            triangles: [u32::MAX; 8],
        };
        for (c, corner) in CORNERS.iter().enumerate() {
            let k = corner.map(|x| x * self.resolution);
            let e = self.surface.evaluate(self.to_point(k), &[]);
            self.figures.exact_evaluations += 1;
            self.figures.winding_evaluations += usize::from(e.winding);
            root.corners[c] = e.value;
            root.triangles[c] = e.triangle;
            self.values.insert(key(k), (e.value, e.triangle));
        }
        self.nodes.push(root);
        Cell {
            node: 0,
            lo: [0, 0, 0],
        }
    }

    /// The cells of `level` worth testing: a cell whose every corner is farther outside than
    /// its diagonal holds no surface and stays a leaf.
    fn prune_outside(&mut self, frontier: &[Cell], level: u32) -> Vec<Cell> {
        let diagonal = 3f64.sqrt() / f64::from(1u32 << level);
        let nodes = &self.nodes;
        let figures = &mut self.figures;
        frontier
            .iter()
            .copied()
            .filter(|cell| {
                let outside = nodes[cell.node as usize]
                    .corners
                    .iter()
                    .all(|&v| v > diagonal);
                figures.pruned_outside += usize::from(outside);
                !outside
            })
            .collect()
    }

    /// Evaluates, in parallel, the points the tested cells need and no cell has evaluated yet.
    fn evaluate_inner_points(&mut self, tested: &[Cell], half: u32) {
        // The points this level needs and has not seen, each with the corners of the first
        // cell that asked for it (a deterministic choice: cells are in a fixed order).
        let mut wanted: Vec<(u64, [u32; 3], usize)> = Vec::new();
        for (index, cell) in tested.iter().enumerate() {
            for_each_inner_point(|i, j, k| {
                let p = lattice(cell, half, i, j, k);
                let kp = key(p);
                if !self.values.contains_key(&kp) {
                    wanted.push((kp, p, index));
                }
            });
        }
        wanted.sort_by_key(|w| w.0);
        wanted.dedup_by_key(|w| w.0);
        let evaluations = parallel_map(&wanted, self.threads, |&(_, p, index)| {
            let cell = &tested[index];
            let node = &self.nodes[cell.node as usize];
            let known: [Known; 8] = std::array::from_fn(|c| Known {
                point: self.to_point(lattice(
                    cell,
                    half,
                    2 * CORNERS[c][0],
                    2 * CORNERS[c][1],
                    2 * CORNERS[c][2],
                )),
                value: node.corners[c],
                triangle: node.triangles[c],
            });
            self.surface.evaluate(self.to_point(p), &known)
        });
        for (w, e) in wanted.iter().zip(&evaluations) {
            self.values.insert(w.0, (e.value, e.triangle));
            self.figures.exact_evaluations += 1;
            self.figures.winding_evaluations += usize::from(e.winding);
        }
    }

    /// Splits every tested cell whose trilinear interpolation misses a point of its 3×3×3
    /// lattice by more than the tolerance; returns the children, the next level's frontier.
    fn split(&mut self, tested: &[Cell], half: u32, level: u32) -> Vec<Cell> {
        let mut next = Vec::new();
        for cell in tested {
            let corners = self.nodes[cell.node as usize].corners;
            let mut lattice_values = [(0.0, 0u32); 27];
            let mut worst = 0.0_f64;
            for k in 0..3u32 {
                for j in 0..3u32 {
                    for i in 0..3u32 {
                        let v = self.values[&key(lattice(cell, half, i, j, k))];
                        lattice_values[(i + 3 * j + 9 * k) as usize] = v;
                        let t = DVec3::new(i as f64, j as f64, k as f64) * 0.5;
                        worst = worst.max((trilinear(&corners, t) - v.0).abs());
                    }
                }
            }
            if worst <= self.tolerance {
                continue;
            }
            let first = self.nodes.len() as u32;
            self.nodes[cell.node as usize].children = first;
            for c in CORNERS {
                let child: [(f64, u32); 8] = std::array::from_fn(|d| {
                    let [i, j, k] = [0, 1, 2].map(|a| c[a] + CORNERS[d][a]);
                    lattice_values[(i + 3 * j + 9 * k) as usize]
                });
                let node = self.nodes.len() as u32;
                self.nodes.push(Node {
                    children: 0,
                    corners: child.map(|v| v.0),
                    triangles: child.map(|v| v.1),
                });
                next.push(Cell {
                    node,
                    lo: [0, 1, 2].map(|a| cell.lo[a] + c[a] * half),
                });
            }
            self.figures.depth = self.figures.depth.max(level + 1);
        }
        next
    }

    /// The finished field: its figures counted and its exact points in lattice order.
    fn finish(mut self) -> OctreeField {
        self.figures.cells = self.nodes.len();
        self.figures.leaves = self.nodes.iter().filter(|n| n.children == 0).count();
        let mut points: Vec<(u64, (f64, u32))> = self.values.into_iter().collect();
        points.sort_unstable_by_key(|p| p.0);
        let resolution = self.resolution as f64;
        let points = points
            .into_iter()
            .map(|(k, v)| {
                let [x, y, z] = unkey(k);
                (DVec3::new(x as f64, y as f64, z as f64) / resolution, v.0)
            })
            .collect();
        OctreeField {
            nodes: self.nodes,
            points,
            figures: self.figures,
        }
    }
}

/// Lattice point `(i, j, k)` (each 0, 1 or 2) of a cell's 3×3×3 lattice, `half` its half side.
fn lattice(cell: &Cell, half: u32, i: u32, j: u32, k: u32) -> [u32; 3] {
    [
        cell.lo[0] + i * half,
        cell.lo[1] + j * half,
        cell.lo[2] + k * half,
    ]
}

impl OctreeField {
    /// Builds the field of `surface` (whose mesh lies in the unit cube), one level at a time:
    /// drop the cells wholly outside, evaluate the level's new lattice points, split the cells
    /// that interpolate badly.
    pub fn build(surface: &SurfaceDistance, options: &OctreeOptions) -> OctreeField {
        let max_depth = options.max_depth.min(DEPTH_LIMIT);
        let mut builder = Builder {
            surface,
            threads: options.threads,
            tolerance: options.tolerance,
            resolution: 1u32 << (max_depth + 1),
            nodes: Vec::new(),
            values: HashMap::default(),
            figures: OctreeFigures::default(),
        };
        let mut frontier = vec![builder.root()];
        for level in 0..max_depth {
            let half = (builder.resolution >> level) / 2;
            let tested = builder.prune_outside(&frontier, level);
            builder.evaluate_inner_points(&tested, half);
            let next = builder.split(&tested, half, level);
            if next.is_empty() {
                break;
            }
            frontier = next;
        }
        builder.finish()
    }

    pub fn figures(&self) -> OctreeFigures {
        self.figures
    }

    /// Every point where the exact distance was evaluated, with its value, in a fixed order.
    pub fn exact_points(&self) -> &[(DVec3, f64)] {
        &self.points
    }

    /// The leaf holding `p` (clamped into the cube): its corner values, its lowest corner and
    /// side.
    fn leaf(&self, p: DVec3) -> (&[f64; 8], DVec3, f64) {
        let mut lo = DVec3::ZERO;
        let mut size = 1.0;
        let mut node = &self.nodes[0];
        while node.children != 0 {
            size *= 0.5;
            let mid = lo + DVec3::splat(size);
            let mut child = 0;
            if p.x >= mid.x {
                child |= 1;
                lo.x = mid.x;
            }
            if p.y >= mid.y {
                child |= 2;
                lo.y = mid.y;
            }
            if p.z >= mid.z {
                child |= 4;
                lo.z = mid.z;
            }
            node = &self.nodes[(node.children + child) as usize];
        }
        (&node.corners, lo, size)
    }

    /// The field's gradient at `p`: the derivative of the trilinear interpolant of the leaf
    /// holding `p` (outside the cube, of the nearest leaf).
    pub fn field_gradient(&self, p: DVec3) -> DVec3 {
        let q = p.clamp(DVec3::ZERO, DVec3::ONE);
        let (c, lo, size) = self.leaf(q);
        let t = ((q - lo) / size).clamp(DVec3::ZERO, DVec3::ONE);
        trilinear_gradient(c, t) / size
    }
}

impl SignedDistance for OctreeField {
    fn signed_distance(&self, p: DVec3) -> f64 {
        let q = p.clamp(DVec3::ZERO, DVec3::ONE);
        let (c, lo, size) = self.leaf(q);
        let t = ((q - lo) / size).clamp(DVec3::ZERO, DVec3::ONE);
        trilinear(c, t) + (p - q).length()
    }

    fn gradient(&self, p: DVec3) -> DVec3 {
        self.field_gradient(p)
    }
}

/// Calls `f(i, j, k)` for the 19 lattice points of a cell that are not corners.
fn for_each_inner_point(mut f: impl FnMut(u32, u32, u32)) {
    for k in 0..3u32 {
        for j in 0..3u32 {
            for i in 0..3u32 {
                if i == 1 || j == 1 || k == 1 {
                    f(i, j, k);
                }
            }
        }
    }
}

/// Trilinear interpolation of corner values at local coordinates `t` in `[0, 1]^3`.
pub fn trilinear(c: &[f64; 8], t: DVec3) -> f64 {
    let x0 = c[0] + (c[1] - c[0]) * t.x;
    let x1 = c[2] + (c[3] - c[2]) * t.x;
    let x2 = c[4] + (c[5] - c[4]) * t.x;
    let x3 = c[6] + (c[7] - c[6]) * t.x;
    let y0 = x0 + (x1 - x0) * t.y;
    let y1 = x2 + (x3 - x2) * t.y;
    y0 + (y1 - y0) * t.z
}

/// The gradient of [`trilinear`] with respect to `t`.
pub fn trilinear_gradient(c: &[f64; 8], t: DVec3) -> DVec3 {
    let lerp = |a: f64, b: f64, s: f64| a + (b - a) * s;
    let dx = lerp(
        lerp(c[1] - c[0], c[3] - c[2], t.y),
        lerp(c[5] - c[4], c[7] - c[6], t.y),
        t.z,
    );
    let dy = lerp(
        lerp(c[2] - c[0], c[3] - c[1], t.x),
        lerp(c[6] - c[4], c[7] - c[5], t.x),
        t.z,
    );
    let dz = lerp(
        lerp(c[4] - c[0], c[5] - c[1], t.x),
        lerp(c[6] - c[2], c[7] - c[3], t.x),
        t.y,
    );
    DVec3::new(dx, dy, dz)
}

fn key(k: [u32; 3]) -> u64 {
    (u64::from(k[2]) << 42) | (u64::from(k[1]) << 21) | u64::from(k[0])
}

fn unkey(k: u64) -> [u32; 3] {
    let mask = (1u64 << 21) - 1;
    [
        (k & mask) as u32,
        ((k >> 21) & mask) as u32,
        (k >> 42) as u32,
    ]
}

/// A multiplicative hash for lattice keys: the default SipHash is several times slower and
/// the keys come from our own lattice, not from an adversary.
#[derive(Default)]
struct LatticeHasher(u64);

impl Hasher for LatticeHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ u64::from(b)).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
    }

    fn write_u64(&mut self, n: u64) {
        self.0 = (n ^ (n >> 29)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        self.0 ^= self.0 >> 32;
    }
}

/// `f` over `items` on up to `threads` scoped threads, results in input order.
pub fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let threads = threads.max(1);
    if threads == 1 || items.len() < 64 {
        return items.iter().map(f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .map(|part| scope.spawn(|| part.iter().map(&f).collect::<Vec<R>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
}
