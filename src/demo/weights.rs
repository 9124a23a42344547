//! Skinning weights for the demo mesh: a smooth falloff over the distance to the bone segments,
//! restricted to the bones a vertex can "see" through the body, keeping the 4 largest.
//! `docs/demo.md` ("Weights") gives the formula and its constants.

use glam::DVec3;

use super::body_plan::METRES_PER_ASF_UNIT;
use super::body_shape::BodyShape;

/// w ∝ visibility / max(d / r, EPSILON)^POWER, with d the distance to the bone and r the bone's
/// radius (the median distance to the vertices for which it is the nearest bone): a vertex on the
/// side of the chest is about one radius from the thorax and three from the upper arm, though
/// nearer to the latter.
pub const POWER: i32 = 4;
/// In bone radii: closer than half its radius, a bone is as close as it gets (this keeps bones
/// that run near the surface, like the toes along the sole, from spiking).
pub const EPSILON: f64 = 0.5;
/// Bones beyond this many times the nearest bone's (relative) distance get no weight; from
/// `CANDIDATE_FADE` times on the weight fades out smoothly to that limit, so there is no jump.
pub const CANDIDATE_REACH: f64 = 3.0;
pub const CANDIDATE_FADE: f64 = 2.0;
/// Influences kept per vertex, as the skinning shader takes them (docs/math.md §8). The fifth
/// largest weight is subtracted from the four kept before normalising, so a bone entering or
/// leaving the four does so at weight 0 and the weights stay continuous over the mesh.
pub const KEPT: usize = 4;
/// Metres: a bone whose line of sight from the vertex leaves the body by this much is hidden.
pub const VISIBILITY_FADE: f64 = 0.01;
/// Metres: the smallest bone radius used (and the radius of a bone no vertex is nearest to).
const MIN_RADIUS: f64 = 0.01;
/// Where along the line from the vertex to the bone's nearest point the field is sampled (the
/// start is on the surface, where the field is 0 anyway).
const SIGHT_SAMPLES: [f64; 6] = [0.2, 0.35, 0.5, 0.65, 0.8, 1.0];

/// The nearest point of segment `a..b` to `p`.
pub fn nearest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2 <= 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
}

/// How visible the bone point `q` is from the surface point `p` (both metres): 1 when the straight
/// line between them stays inside the body, falling linearly to 0 as the line's furthest excursion
/// outside reaches `VISIBILITY_FADE`. Continuous in p, so the weights are too.
fn visibility(shape: &BodyShape, p: DVec3, q: DVec3) -> f64 {
    let outside = SIGHT_SAMPLES
        .iter()
        .map(|&t| shape.value(p + (q - p) * t))
        .fold(f64::MIN, f64::max);
    (1.0 - outside.max(0.0) / VISIBILITY_FADE).clamp(0.0, 1.0)
}

fn smoothstep(edge0: f64, edge1: f64, x: f64) -> f64 {
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Per segment, the median distance (metres) to the vertices nearest to it.
fn bone_radii(positions: &[DVec3], segments: &[(DVec3, DVec3)]) -> Vec<f64> {
    let mut distances: Vec<Vec<f64>> = vec![Vec::new(); segments.len()];
    for &p in positions {
        let nearest = segments
            .iter()
            .map(|&(a, b)| (p - nearest_on_segment(p, a, b)).length())
            .enumerate()
            .min_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((j, d)) = nearest {
            distances[j].push(d);
        }
    }
    distances
        .into_iter()
        .map(|mut d| {
            if d.is_empty() {
                return MIN_RADIUS;
            }
            d.sort_by(f64::total_cmp);
            d[d.len() / 2].max(MIN_RADIUS)
        })
        .collect()
}

/// Weights of every vertex (ASF units) for every segment (ASF units), row-major, rows summing to 1
/// with at most `KEPT` non-zero entries. `shape` is the body the mesh was made from (metres).
///
/// `group[j]` names the candidate segment j competes as: segments that always move together (the
/// two hip joints, rigid with the root) share a group, so they do not crowd other bones out of
/// the four kept; a group's weight goes to its member with the largest raw weight, which for
/// bones that move together changes nothing in the skinning.
pub fn falloff_weights(
    positions: &[DVec3],
    segments: &[(DVec3, DVec3)],
    group: &[usize],
    shape: &BodyShape,
) -> Vec<f64> {
    let bones = segments.len();
    let mut weights = vec![0.0; positions.len() * bones];
    if bones == 0 || group.len() != bones {
        return weights;
    }
    let positions: Vec<DVec3> = positions.iter().map(|&p| p * METRES_PER_ASF_UNIT).collect();
    let segments: Vec<(DVec3, DVec3)> = segments
        .iter()
        .map(|&(a, b)| (a * METRES_PER_ASF_UNIT, b * METRES_PER_ASF_UNIT))
        .collect();
    let radius = bone_radii(&positions, &segments);
    let mut relative = vec![0.0; bones];
    // Per group: (summed weight, member with the largest weight, that weight).
    let mut groups: Vec<(f64, usize, f64)> = Vec::with_capacity(bones);
    let mut raw: Vec<(usize, f64)> = Vec::with_capacity(bones);
    for (row, &p) in weights.chunks_mut(bones).zip(&positions) {
        let mut nearest = 0;
        for (j, &(a, b)) in segments.iter().enumerate() {
            relative[j] = (p - nearest_on_segment(p, a, b)).length() / radius[j];
            if relative[j] < relative[nearest] {
                nearest = j;
            }
        }
        let closest = relative[nearest].max(EPSILON);
        groups.clear();
        groups.resize(bones, (0.0, 0, 0.0));
        for (j, &(a, b)) in segments.iter().enumerate() {
            let ratio = relative[j].max(EPSILON) / closest;
            if ratio >= CANDIDATE_REACH {
                continue;
            }
            let taper = 1.0 - smoothstep(CANDIDATE_FADE, CANDIDATE_REACH, ratio);
            let sight = visibility(shape, p, nearest_on_segment(p, a, b));
            let w = taper * sight / relative[j].max(EPSILON).powi(POWER);
            let g = &mut groups[group[j].min(bones - 1)];
            g.0 += w;
            if w > g.2 {
                (g.1, g.2) = (j, w);
            }
        }
        raw.clear();
        raw.extend(groups.iter().filter(|g| g.0 > 0.0).map(|g| (g.1, g.0)));
        // Largest first; ties go to the lower bone index, as the skinning preparation does.
        raw.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
        let fifth = raw.get(KEPT).map_or(0.0, |&(_, w)| w);
        raw.truncate(KEPT);
        let total: f64 = raw.iter().map(|&(_, w)| w - fifth).sum();
        if total > 0.0 {
            for &(j, w) in &raw {
                row[j] = (w - fifth) / total;
            }
        } else {
            // Nothing visible (cannot happen on a body that holds its skeleton): the nearest bone.
            row[nearest] = 1.0;
        }
    }
    weights
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_point_clamps_to_the_segment_ends() {
        let (a, b) = (DVec3::ZERO, DVec3::X);
        assert_eq!(
            nearest_on_segment(DVec3::new(0.5, 2.0, 0.0), a, b),
            DVec3::new(0.5, 0.0, 0.0)
        );
        assert_eq!(nearest_on_segment(DVec3::new(-3.0, 1.0, 0.0), a, b), a);
        assert_eq!(nearest_on_segment(DVec3::new(4.0, 1.0, 0.0), a, b), b);
    }
}
