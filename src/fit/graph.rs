//! The graph the search embeds the skeleton into: one vertex per medial sphere centre, one edge
//! per connection the geometric stage allowed, weighted by the Euclidean length between centres,
//! with every shortest path precomputed (docs/rigging.md, "The graph and the search").

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::DVec3;

use crate::fit::field::{MedialSpheres, Sphere};

/// No predecessor: the source itself, or a vertex the source cannot reach.
const NO_VERTEX: u32 = u32::MAX;

/// The sphere graph with all-pairs shortest paths. Distances and predecessors are dense
/// `n × n` tables: for the ~1000 spheres of a character that is 8 MB and 4 MB, and every
/// penalty of the search reads them in constant time.
#[derive(Clone, Debug)]
pub struct SphereGraph {
    spheres: Vec<Sphere>,
    adjacency: Vec<Vec<(usize, f64)>>,
    edge_count: usize,
    /// `distance[a * n + b]`: the shortest path length from `a` to `b` (infinite when apart).
    distance: Vec<f64>,
    /// `previous[a * n + b]`: the vertex before `b` on the shortest path from `a`.
    previous: Vec<u32>,
}

/// A heap entry of Dijkstra's search: the smallest distance pops first, ties by vertex index,
/// so the predecessors (and hence every path) are deterministic.
#[derive(Clone, Copy, PartialEq)]
struct Reached {
    distance: f64,
    vertex: usize,
}

impl Eq for Reached {}

impl Ord for Reached {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .distance
            .total_cmp(&self.distance)
            .then_with(|| other.vertex.cmp(&self.vertex))
    }
}

impl PartialOrd for Reached {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl SphereGraph {
    /// Builds the graph and runs Dijkstra from every vertex, on every available core (the rows
    /// are independent). Edges naming a sphere that does not exist, and self-loops, are ignored.
    pub fn new(medial: &MedialSpheres) -> SphereGraph {
        let n = medial.spheres.len();
        let mut adjacency: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut edge_count = 0;
        for &(a, b) in &medial.edges {
            if a >= n || b >= n || a == b {
                continue;
            }
            let length = medial.spheres[a].centre.distance(medial.spheres[b].centre);
            adjacency[a].push((b, length));
            adjacency[b].push((a, length));
        }
        for list in &mut adjacency {
            list.sort_by_key(|x| x.0);
            list.dedup_by(|x, y| x.0 == y.0);
            edge_count += list.len();
        }
        let edge_count = edge_count / 2;
        let mut distance = vec![f64::INFINITY; n * n];
        let mut previous = vec![NO_VERTEX; n * n];
        let threads = std::thread::available_parallelism()
            .map_or(1, |t| t.get())
            .clamp(1, 8);
        let rows_per_thread = n.div_ceil(threads).max(1);
        if n > 0 {
            std::thread::scope(|scope| {
                for (chunk, (dist_rows, prev_rows)) in distance
                    .chunks_mut(rows_per_thread * n)
                    .zip(previous.chunks_mut(rows_per_thread * n))
                    .enumerate()
                {
                    let adjacency = &adjacency;
                    scope.spawn(move || {
                        let first = chunk * rows_per_thread;
                        for (r, (d, p)) in dist_rows
                            .chunks_mut(n)
                            .zip(prev_rows.chunks_mut(n))
                            .enumerate()
                        {
                            dijkstra(adjacency, first + r, d, p);
                        }
                    });
                }
            });
        }
        SphereGraph {
            spheres: medial.spheres.clone(),
            adjacency,
            edge_count,
            distance,
            previous,
        }
    }

    /// Number of vertices (spheres).
    pub fn len(&self) -> usize {
        self.spheres.len()
    }

    pub fn is_empty(&self) -> bool {
        self.spheres.is_empty()
    }

    /// Number of distinct edges.
    pub fn edge_count(&self) -> usize {
        self.edge_count
    }

    pub fn sphere(&self, v: usize) -> Sphere {
        self.spheres[v]
    }

    pub fn spheres(&self) -> &[Sphere] {
        &self.spheres
    }

    pub fn centre(&self, v: usize) -> DVec3 {
        self.spheres[v].centre
    }

    /// The neighbours of `v` with the edge lengths, by increasing index.
    pub fn neighbours(&self, v: usize) -> &[(usize, f64)] {
        &self.adjacency[v]
    }

    /// The connected parts of the graph, each as its vertices in increasing order; the part
    /// with the most sphere volume (the sum of the radii cubed) first, ties by lowest vertex.
    pub fn components(&self) -> Vec<Vec<usize>> {
        let n = self.len();
        let mut seen = vec![false; n];
        let mut parts = Vec::new();
        for start in 0..n {
            if seen[start] {
                continue;
            }
            seen[start] = true;
            let (mut part, mut stack) = (Vec::new(), vec![start]);
            while let Some(v) = stack.pop() {
                part.push(v);
                for &(u, _) in &self.adjacency[v] {
                    if !seen[u] {
                        seen[u] = true;
                        stack.push(u);
                    }
                }
            }
            part.sort_unstable();
            parts.push(part);
        }
        let volume =
            |part: &[usize]| -> f64 { part.iter().map(|&v| self.spheres[v].radius.powi(3)).sum() };
        parts.sort_by(|a, b| volume(b).total_cmp(&volume(a)).then(a[0].cmp(&b[0])));
        parts
    }

    /// The shortest path length from `a` to `b`; infinite when they are not connected.
    pub fn distance(&self, a: usize, b: usize) -> f64 {
        self.distance[a * self.len() + b]
    }

    /// The vertices of the shortest path from `a` to `b`, both included; empty when they are
    /// not connected.
    pub fn path(&self, a: usize, b: usize) -> Vec<usize> {
        let n = self.len();
        if !self.distance(a, b).is_finite() {
            return Vec::new();
        }
        let mut path = vec![b];
        let mut v = b;
        while v != a {
            let before = self.previous[a * n + v];
            if before == NO_VERTEX {
                return Vec::new();
            }
            v = before as usize;
            path.push(v);
        }
        path.reverse();
        path
    }
}

/// Single-source shortest paths from `source` into one row of each table.
fn dijkstra(adjacency: &[Vec<(usize, f64)>], source: usize, dist: &mut [f64], prev: &mut [u32]) {
    let mut heap = BinaryHeap::new();
    dist[source] = 0.0;
    heap.push(Reached {
        distance: 0.0,
        vertex: source,
    });
    while let Some(Reached { distance, vertex }) = heap.pop() {
        if distance > dist[vertex] {
            continue;
        }
        for &(next, length) in &adjacency[vertex] {
            let through = distance + length;
            if through < dist[next] {
                dist[next] = through;
                prev[next] = vertex as u32;
                heap.push(Reached {
                    distance: through,
                    vertex: next,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(x: f64, y: f64) -> Sphere {
        Sphere {
            centre: DVec3::new(x, y, 0.0),
            radius: 0.1,
        }
    }

    /// A unit square 0-1-2-3 with the diagonal 0-2, and an isolated vertex 4.
    fn square() -> SphereGraph {
        SphereGraph::new(&MedialSpheres {
            spheres: vec![
                sphere(0.0, 0.0),
                sphere(1.0, 0.0),
                sphere(1.0, 1.0),
                sphere(0.0, 1.0),
                sphere(5.0, 5.0),
            ],
            edges: vec![(0, 1), (1, 2), (2, 3), (0, 3), (0, 2), (0, 1)],
        })
    }

    #[test]
    fn the_square_and_the_lone_vertex_are_two_parts_the_square_first() {
        assert_eq!(square().components(), vec![vec![0, 1, 2, 3], vec![4]]);
        // A lone sphere bigger than the square's four together comes first.
        let mut spheres = square().spheres().to_vec();
        spheres[4].radius = 0.2;
        let graph = SphereGraph::new(&MedialSpheres {
            spheres,
            edges: vec![(0, 1), (1, 2), (2, 3)],
        });
        assert_eq!(graph.components(), vec![vec![4], vec![0, 1, 2, 3]]);
    }

    #[test]
    fn the_diagonal_is_shorter_than_two_sides() {
        let graph = square();
        assert_eq!(graph.edge_count(), 5);
        assert!((graph.distance(0, 2) - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(graph.path(0, 2), vec![0, 2]);
        assert!((graph.distance(1, 3) - 2.0).abs() < 1e-12);
        assert_eq!(graph.path(1, 3).len(), 3);
    }

    #[test]
    fn distances_are_symmetric_and_zero_on_the_diagonal() {
        let graph = square();
        for a in 0..4 {
            assert_eq!(graph.distance(a, a), 0.0);
            assert_eq!(graph.path(a, a), vec![a]);
            for b in 0..4 {
                assert!((graph.distance(a, b) - graph.distance(b, a)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn an_unreachable_vertex_is_infinitely_far_and_has_no_path() {
        let graph = square();
        assert!(graph.distance(0, 4).is_infinite());
        assert!(graph.path(0, 4).is_empty());
    }

    #[test]
    fn every_path_is_as_long_as_its_distance() {
        // A 6 x 6 grid with unit edges: the distance from corner to corner is 10.
        let mut spheres = Vec::new();
        let mut edges = Vec::new();
        for j in 0..6 {
            for i in 0..6 {
                spheres.push(sphere(i as f64, j as f64));
                let v = j * 6 + i;
                if i > 0 {
                    edges.push((v - 1, v));
                }
                if j > 0 {
                    edges.push((v - 6, v));
                }
            }
        }
        let graph = SphereGraph::new(&MedialSpheres { spheres, edges });
        assert!((graph.distance(0, 35) - 10.0).abs() < 1e-12);
        for (a, b) in [(0, 35), (5, 30), (7, 22)] {
            let path = graph.path(a, b);
            let length: f64 = path
                .windows(2)
                .map(|w| graph.centre(w[0]).distance(graph.centre(w[1])))
                .sum();
            assert!((length - graph.distance(a, b)).abs() < 1e-12);
        }
    }
}
