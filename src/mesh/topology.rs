//! Edge and component structure of a triangle mesh: is it closed, edge-manifold and
//! consistently oriented, and how many connected pieces does it have?
//!
//! Bone heat needs all of this: the inside of the mesh (for visibility) is only defined for a
//! closed, consistently oriented surface, and the heat equation decouples into one problem per
//! connected component (docs/weights.md, "Robustness").

use super::error::MeshError;

/// What [`analyse`] found. Edges are given as vertex pairs `[low, high]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topology {
    /// Edges used by exactly one triangle (holes in the surface).
    pub boundary_edges: Vec<[u32; 2]>,
    /// Edges used by three or more triangles.
    pub non_manifold_edges: Vec<[u32; 2]>,
    /// Edges used by two triangles that traverse it in the same direction (one of them is flipped).
    pub misoriented_edges: Vec<[u32; 2]>,
    /// Connected component of each vertex, numbered 0.. in order of the lowest vertex; a
    /// vertex used by no triangle gets a label of its own, after all the others.
    pub component_of_vertex: Vec<u32>,
    /// Number of connected components among vertices used by some triangle.
    pub components: usize,
    /// Number of labels in `component_of_vertex` (components plus unused vertices).
    pub labels: usize,
}

/// Classifies every edge of `triangles` (indices must be `< vertex_count`) and labels the
/// connected components. Vertices used by no triangle form components of their own.
pub fn analyse(vertex_count: usize, triangles: &[[u32; 3]]) -> Topology {
    // One entry per half-edge: the undirected key, and whether it runs low -> high.
    let mut half_edges: Vec<(u64, bool)> = Vec::with_capacity(triangles.len() * 3);
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            half_edges.push(((u64::from(lo) << 32) | u64::from(hi), a < b));
        }
    }
    half_edges.sort_unstable();

    let mut boundary_edges = Vec::new();
    let mut non_manifold_edges = Vec::new();
    let mut misoriented_edges = Vec::new();
    for group in half_edges.chunk_by(|x, y| x.0 == y.0) {
        let key = group[0].0;
        let edge = [(key >> 32) as u32, key as u32];
        match group {
            [_] => boundary_edges.push(edge),
            [(_, d1), (_, d2)] => {
                if d1 == d2 {
                    misoriented_edges.push(edge);
                }
            }
            _ => non_manifold_edges.push(edge),
        }
    }

    let (component_of_vertex, components, labels) = label_components(vertex_count, triangles);
    Topology {
        boundary_edges,
        non_manifold_edges,
        misoriented_edges,
        component_of_vertex,
        components,
        labels,
    }
}

/// The surface checks, in the order the callers report them: holes (unless `allow_open`),
/// then faces wound against their neighbours. Edges of three or more triangles (a fin, a
/// skirt sewn onto a waist) are not refused: the winding number still tells inside from
/// outside, and the heat equation is defined on them; the callers say how many there are.
pub fn check(t: &Topology, allow_open: bool) -> Result<(), MeshError> {
    if let Some(&edge) = t.boundary_edges.first()
        && !allow_open
    {
        return Err(MeshError::OpenMesh {
            count: t.boundary_edges.len(),
            edge,
        });
    }
    if let Some(&edge) = t.misoriented_edges.first() {
        return Err(MeshError::InconsistentOrientation {
            count: t.misoriented_edges.len(),
            edge,
        });
    }
    Ok(())
}

/// `triangles` with the faces wound against their neighbours turned round, and how many were:
/// each piece, walked across its edges of exactly two triangles, is given one winding, the
/// one most of its faces already have (a few flipped faces in an export, which a modeller's
/// "recalculate normals" fixes too). Whether that winding faces outward is the caller's
/// (the signed volume). `None` when every face already agrees with its neighbours, or when a
/// piece cannot be wound consistently (a Möbius strip; the misoriented edges stay for
/// [`check`] to report). Edges of one or three and more triangles are not walked across.
pub fn consistently_wound(triangles: &[[u32; 3]]) -> Option<(Vec<[u32; 3]>, usize)> {
    // Half-edges by undirected key, with their triangle and whether they run low -> high.
    let mut half_edges: Vec<(u64, u32, bool)> = Vec::with_capacity(triangles.len() * 3);
    for (i, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            half_edges.push(((u64::from(lo) << 32) | u64::from(hi), i as u32, a < b));
        }
    }
    half_edges.sort_unstable();
    // Neighbours across two-triangle edges: (triangle, whether the two disagree).
    let mut neighbours: Vec<Vec<(u32, bool)>> = vec![Vec::new(); triangles.len()];
    let mut disagreeing = 0;
    for group in half_edges.chunk_by(|x, y| x.0 == y.0) {
        if let [(_, t1, d1), (_, t2, d2)] = group {
            neighbours[*t1 as usize].push((*t2, d1 == d2));
            neighbours[*t2 as usize].push((*t1, d1 == d2));
            disagreeing += usize::from(d1 == d2);
        }
    }
    if disagreeing == 0 {
        return None;
    }
    let mut flip: Vec<Option<bool>> = vec![None; triangles.len()];
    let mut out = triangles.to_vec();
    let mut flipped = 0;
    for seed in 0..triangles.len() {
        if flip[seed].is_some() {
            continue;
        }
        flip[seed] = Some(false);
        let mut piece = vec![seed];
        let mut next = 0;
        while let Some(&t) = piece.get(next) {
            next += 1;
            let here = flip[t] == Some(true);
            for &(n, differs) in &neighbours[t] {
                let wanted = here ^ differs;
                match flip[n as usize] {
                    None => {
                        flip[n as usize] = Some(wanted);
                        piece.push(n as usize);
                    }
                    Some(f) if f != wanted => return None,
                    Some(_) => {}
                }
            }
        }
        // Keep the winding most of the piece has: turn the minority round.
        let against = piece.iter().filter(|&&t| flip[t] == Some(true)).count();
        let turn_flipped = 2 * against <= piece.len();
        for &t in &piece {
            if (flip[t] == Some(true)) == turn_flipped {
                out[t].swap(1, 2);
                flipped += 1;
            }
        }
    }
    (flipped > 0).then_some((out, flipped))
}

/// Union-find over the triangles' vertices; returns the label of each vertex, the number of
/// components with a triangle, and the number of labels.
fn label_components(vertex_count: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, usize, usize) {
    let mut used = vec![false; vertex_count];
    for t in triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    for t in triangles {
        for k in 1..3 {
            let (ra, rb) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
            if ra != rb {
                // Keep the lower root so labels come out in order of the lowest vertex.
                let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
                parent[hi as usize] = lo;
            }
        }
    }
    let mut label = vec![u32::MAX; vertex_count];
    let mut count = 0u32;
    for v in (0..vertex_count as u32).filter(|&v| used[v as usize]) {
        let root = find(&mut parent, v);
        if label[root as usize] == u32::MAX {
            label[root as usize] = count;
            count += 1;
        }
        label[v as usize] = label[root as usize];
    }
    let components = count as usize;
    for v in (0..vertex_count).filter(|&v| !used[v]) {
        label[v] = count;
        count += 1;
    }
    (label, components, count as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron with outward (counter-clockwise seen from outside) faces.
    fn tetrahedron() -> Vec<[u32; 3]> {
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    }

    #[test]
    fn tetrahedron_is_closed_manifold_and_oriented() {
        let t = analyse(4, &tetrahedron());
        assert!(t.boundary_edges.is_empty());
        assert!(t.non_manifold_edges.is_empty());
        assert!(t.misoriented_edges.is_empty());
        assert_eq!(t.components, 1);
    }

    #[test]
    fn missing_face_leaves_its_three_edges_on_the_boundary() {
        let mut tris = tetrahedron();
        tris.pop(); // [0, 3, 2]
        let t = analyse(4, &tris);
        assert_eq!(t.boundary_edges, vec![[0, 2], [0, 3], [2, 3]]);
    }

    #[test]
    fn flipped_face_makes_its_edges_misoriented() {
        let mut tris = tetrahedron();
        tris[0] = [0, 1, 2];
        let t = analyse(4, &tris);
        assert_eq!(t.misoriented_edges, vec![[0, 1], [0, 2], [1, 2]]);
    }

    /// Two faces of a tetrahedron turned round are turned back, the two only (the majority
    /// winding kept), and the result is consistent; a consistent mesh gives `None`.
    #[test]
    fn a_few_flipped_faces_are_wound_back_with_their_piece() {
        assert_eq!(consistently_wound(&tetrahedron()), None);
        let mut tris = tetrahedron();
        tris.extend(tetrahedron().iter().map(|t| t.map(|v| v + 4)));
        // One face flipped in the first tetrahedron, three of four in the second: there the
        // flipped ones are the majority, so the unflipped one is turned.
        tris[0] = [0, 1, 2];
        for t in &mut tris[5..8] {
            t.swap(1, 2);
        }
        let (wound, flipped) = consistently_wound(&tris).expect("flipped faces");
        assert_eq!(flipped, 2);
        assert_eq!(wound[0], [0, 2, 1]);
        assert_eq!(wound[4], [4, 5, 6]);
        assert!(analyse(8, &wound).misoriented_edges.is_empty());
    }

    #[test]
    fn third_face_on_an_edge_is_non_manifold() {
        let mut tris = tetrahedron();
        tris.push([0, 1, 4]);
        let t = analyse(5, &tris);
        assert_eq!(t.non_manifold_edges, vec![[0, 1]]);
    }

    #[test]
    fn two_tetrahedra_are_two_components() {
        let mut tris = tetrahedron();
        tris.extend(tetrahedron().iter().map(|t| t.map(|v| v + 4)));
        let t = analyse(8, &tris);
        assert_eq!(t.components, 2);
        assert_eq!(t.component_of_vertex, vec![0, 0, 0, 0, 1, 1, 1, 1]);
    }

    #[test]
    fn unused_vertex_is_labelled_after_the_components_and_not_counted() {
        let t = analyse(
            5,
            &tetrahedron()
                .iter()
                .map(|t| t.map(|v| v + 1))
                .collect::<Vec<_>>(),
        );
        assert_eq!(t.components, 1);
        assert_eq!(t.labels, 2);
        assert_eq!(t.component_of_vertex, vec![1, 0, 0, 0, 0]);
    }
}
