//! Vertices at exactly the same place, joined. A mesh split along its UV or normal seams (as
//! glTF and FBX converters write OBJ, one vertex per distinct attribute set) or a triangle soup
//! (each face with its own three vertices, as from STL) has the topology of many open patches,
//! although its surface is one closed body: the fit would read it as sheets enclosing nothing
//! and bone heat would diffuse in each patch alone. Joined, it is the closed body it draws.
//!
//! Only exact equality joins (coordinates bit for bit, -0 and +0 alike): no tolerance is
//! guessed, so two distinct vertices that merely lie close (lips, fingers touching) stay apart,
//! and a mesh without duplicates is left exactly as it was.

use std::collections::HashMap;

use glam::DVec3;

/// The triangles with every corner renumbered to the first position (lowest index) at exactly
/// its place, and how many referenced positions were joined onto another.
#[derive(Clone, Debug, PartialEq)]
pub struct Welded {
    pub triangles: Vec<[u32; 3]>,
    pub joined: usize,
    /// Per input position: the position it was joined onto (itself when none).
    pub canonical: Vec<u32>,
}

/// `triangles` with exactly coincident positions joined; `None` when no referenced position
/// repeats another. Corners out of range are kept as they are, for the caller's own error.
pub fn weld_exact(positions: &[DVec3], triangles: &[[u32; 3]]) -> Option<Welded> {
    let mut referenced = vec![false; positions.len()];
    for &v in triangles.iter().flatten() {
        if let Some(slot) = referenced.get_mut(v as usize) {
            *slot = true;
        }
    }
    // Adding 0.0 turns -0.0 into +0.0, so the two spellings of zero compare equal.
    let key = |p: DVec3| {
        [
            (p.x + 0.0).to_bits(),
            (p.y + 0.0).to_bits(),
            (p.z + 0.0).to_bits(),
        ]
    };
    let mut first: HashMap<[u64; 3], u32> = HashMap::new();
    let mut canonical: Vec<u32> = (0..positions.len() as u32).collect();
    let mut joined = 0;
    for (i, p) in positions.iter().enumerate().filter(|(i, _)| referenced[*i]) {
        let at = *first.entry(key(*p)).or_insert(i as u32);
        if at as usize != i {
            canonical[i] = at;
            joined += 1;
        }
    }
    if joined == 0 {
        return None;
    }
    let triangles = triangles
        .iter()
        .map(|t| t.map(|v| canonical.get(v as usize).copied().unwrap_or(v)))
        .collect();
    Some(Welded {
        triangles,
        joined,
        canonical,
    })
}

/// Per triangle: whether an earlier one has the same three corners, in either winding. The
/// two sides of a double-sided face (a hair card exported with its back), once their copies
/// are joined, would make every edge of it one of four triangles; kept once, the face is the
/// sheet it draws.
pub fn repeated_faces(triangles: &[[u32; 3]]) -> Vec<bool> {
    let mut seen = std::collections::HashSet::with_capacity(triangles.len());
    triangles
        .iter()
        .map(|t| {
            let mut key = *t;
            key.sort_unstable();
            !seen.insert(key)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron written as a soup (12 vertices, each face its own three) joins back to
    /// its 4 corners: 8 joined, every face on the first copies; -0 meets +0.
    #[test]
    fn a_tetrahedron_soup_joins_to_its_four_corners() {
        let corners = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let mut positions = Vec::new();
        let mut soup = Vec::new();
        for f in faces {
            let base = positions.len() as u32;
            for c in f {
                positions.push(corners[c]);
            }
            soup.push([base, base + 1, base + 2]);
        }
        positions[3] = DVec3::new(-0.0, 0.0, -0.0);
        let welded = weld_exact(&positions, &soup).expect("duplicates");
        assert_eq!(welded.joined, 8);
        // Written out by hand: the first copy of each corner is at 0 (corner 0), 2 (corner 1),
        // 1 (corner 2) and 5 (corner 3).
        assert_eq!(
            welded.triangles,
            [[0, 1, 2], [0, 2, 5], [0, 5, 1], [2, 1, 5]]
        );
    }

    /// The back of a double-sided face repeats its front; a face sharing only an edge does not.
    #[test]
    fn a_face_and_its_back_repeat() {
        let faces = [[0, 1, 2], [0, 2, 1], [2, 0, 1], [1, 2, 3]];
        assert_eq!(repeated_faces(&faces), [false, true, true, false]);
    }

    /// A mesh without duplicates, and positions no triangle uses, are left alone; vertices
    /// merely close together are not joined.
    #[test]
    fn distinct_or_unreferenced_positions_are_not_joined() {
        let positions = [
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::new(1e-12, 0.0, 0.0),
            DVec3::ZERO,
        ];
        assert_eq!(weld_exact(&positions, &[[0, 1, 2], [3, 1, 2]]), None);
        // Position 4 repeats 0 but no triangle uses it.
        assert_eq!(weld_exact(&positions, &[[0, 1, 2]]), None);
        // Out of range corners pass through for the caller's error.
        let welded = weld_exact(&positions, &[[0, 1, 2], [4, 1, 9]]).unwrap();
        assert_eq!(welded.triangles, [[0, 1, 2], [0, 1, 9]]);
    }
}
