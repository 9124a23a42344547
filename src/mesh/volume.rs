//! The signed volume of a triangle mesh, which tells outward from inward winding.

use glam::DVec3;

/// Six times the enclosed volume; negative when the faces wind clockwise seen from outside.
pub fn signed_volume(positions: &[DVec3], triangles: &[[u32; 3]]) -> f64 {
    // Relative to the centroid, for precision far from the origin.
    let centre = positions.iter().sum::<DVec3>() / positions.len().max(1) as f64;
    triangles
        .iter()
        .map(|t| {
            let p = t.map(|v| positions[v as usize] - centre);
            p[0].dot(p[1].cross(p[2]))
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::signed_volume;
    use glam::DVec3;

    #[test]
    fn a_unit_tetrahedron_has_six_times_a_sixth() {
        // The corner tetrahedron of the unit cube: volume 1/6, so six times it is 1.
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let outward = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        assert!((signed_volume(&p, &outward) - 1.0).abs() < 1e-12);
        let inward: Vec<[u32; 3]> = outward.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!((signed_volume(&p, &inward) + 1.0).abs() < 1e-12);
    }
}
