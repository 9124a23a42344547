//! Which bone each vertex "sees": the nearest bone whose closest point can be reached from the
//! vertex by a straight segment that stays inside the mesh (docs/weights.md, "Visibility").
//!
//! Two tests decide whether bone `b` is visible from vertex `v` with closest point `p` on `b`:
//!
//! 1. **Cone.** `v - p` lies within 60° of the vertex normal. This is Pinocchio's
//!    `vectorInCone`: in a crease (an armpit, between the legs) the nearest bone of the other
//!    side can be reached through a thin sliver of the inside, but it is not the bone the skin
//!    there belongs to.
//! 2. **Segment.** The segment `v → p` does not leave the mesh, checked by intersecting it
//!    with the triangles (through the [`TriangleBvh`]). Like Pinocchio, which marches a
//!    distance field with a tolerance, short excursions are forgiven: the segment may leave the
//!    mesh for a chord of at most `2 tolerance` (so no point of it is deeper outside than
//!    `tolerance`), and may end outside within `tolerance` of the surface (a bone that pokes
//!    out slightly, such as a finger tip).
//!
//! The segment starts on the surface, where "inside" is undecided, so the test starts a tiny
//! step along it (a thousandth of the vertex's shortest edge) and takes the winding number of
//! that point from a ray to infinity. At a sharp rim (the edge of a cylinder's cap) the cone
//! test can pass while the segment leaves through the cap at once: the step then lands
//! outside, and the segment counts as outside from its start.

use crate::mesh::bvh::{Crossing, Hit, TriangleBvh};
use glam::DVec3;

/// `cos 60°`: the half-angle of the visibility cone around the vertex normal (Pinocchio's).
pub const CONE_COS: f64 = 0.5;

/// Two bones whose distances differ by less than this fraction are equally near (Pinocchio
/// uses 1e-4): at the outside of an elbow the nearest point is the joint both bones share.
pub const TIE_RELATIVE: f64 = 1e-4;

/// A bone of the heat equation: the segment from the parent joint to the joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bone {
    pub head: DVec3,
    pub tail: DVec3,
}

impl Bone {
    /// The point of the segment nearest to `p` (the head, for a zero-length bone).
    pub fn closest_point(&self, p: DVec3) -> DVec3 {
        let d = self.tail - self.head;
        let len_sq = d.length_squared();
        if len_sq <= 0.0 {
            return self.head;
        }
        let s = ((p - self.head).dot(d) / len_sq).clamp(0.0, 1.0);
        self.head + s * d
    }

    pub fn distance(&self, p: DVec3) -> f64 {
        (p - self.closest_point(p)).length()
    }
}

/// The nearest bone(s) a vertex sees, and the distance to them.
#[derive(Debug, Clone, PartialEq)]
pub struct SeenBones {
    pub distance: f64,
    /// One bone, or several that are equally near (within [`TIE_RELATIVE`]), ascending.
    pub bones: Vec<usize>,
}

/// Unit vertex normals: the normalised sum of the unit normals of the triangles around each
/// vertex (zero where every triangle around the vertex is degenerate). `flip` reverses them,
/// for a mesh whose faces wind clockwise seen from outside.
pub fn vertex_normals(positions: &[DVec3], triangles: &[[u32; 3]], flip: bool) -> Vec<DVec3> {
    let mut sum = vec![DVec3::ZERO; positions.len()];
    for t in triangles {
        let p = t.map(|v| positions[v as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        for &v in t {
            sum[v as usize] += n;
        }
    }
    let sign = if flip { -1.0 } else { 1.0 };
    sum.into_iter()
        .map(|n| sign * n.normalize_or_zero())
        .collect()
}

/// Sorts `hits` by `t` and drops the second of two hits with the same crossing at the same
/// point: a segment through a shared edge or vertex meets every triangle there once. `scale`
/// is the length below which differences in `t` are rounding (relative to it).
fn merged(mut hits: Vec<Hit>, scale: f64) -> Vec<Hit> {
    hits.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut out: Vec<Hit> = Vec::with_capacity(hits.len());
    for h in hits {
        if let Some(last) = out.last()
            && last.crossing == h.crossing
            && h.t - last.t <= 1e-10 * scale.max(h.t.abs())
        {
            continue;
        }
        out.push(h);
    }
    out
}

/// +1 for a crossing that leaves the mesh, -1 for one that enters it.
fn exit_sign(h: &Hit, flip: bool) -> i32 {
    if (h.crossing == Crossing::Leaving) != flip {
        1
    } else {
        -1
    }
}

/// Whether the segment from a surface point `from` to `to` stays inside the mesh, forgiving
/// excursions up to `tolerance` deep (see the module documentation). The inside test starts
/// `step` along the segment (at most half of it). `flip` as in [`vertex_normals`].
pub fn segment_stays_inside(
    bvh: &TriangleBvh,
    from: DVec3,
    to: DVec3,
    step: f64,
    tolerance: f64,
    flip: bool,
) -> bool {
    let length = (to - from).length();
    if length == 0.0 {
        return true;
    }
    let dir = (to - from) / length;
    let step = step.min(0.5 * length);
    let start = from + step * dir;
    // t is the distance from `start`; the segment ends at t = length - step.
    let end = length - step;
    let hits = merged(bvh.hits(start, dir, f64::INFINITY), length);
    // The winding number at `start`: crossings out minus crossings in, on to infinity.
    let mut depth: i32 = hits.iter().map(|h| exit_sign(h, flip)).sum();
    let mut outside_since: Option<f64> = (depth <= 0).then_some(-step);
    for h in hits.iter().take_while(|h| h.t <= end) {
        depth -= exit_sign(h, flip);
        if depth <= 0 && outside_since.is_none() {
            outside_since = Some(h.t);
        } else if depth >= 1
            && let Some(t0) = outside_since.take()
            && h.t - t0 > 2.0 * tolerance
        {
            return false;
        }
    }
    match outside_since {
        Some(t0) => end - t0 <= tolerance,
        None => true,
    }
}

/// The fraction of a vertex's shortest edge that the segment test steps in before it decides
/// whether it is inside.
pub const START_STEP: f64 = 1e-3;

/// The length of the shortest edge at each vertex (infinite for a vertex in no triangle).
pub fn shortest_edges(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut shortest = vec![f64::INFINITY; positions.len()];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let l = (positions[a] - positions[b]).length();
            shortest[a] = shortest[a].min(l);
            shortest[b] = shortest[b].min(l);
        }
    }
    shortest
}

/// Which bone heats a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VisibilityRule {
    /// The nearest bone among those the vertex sees (the paper's and issue's definition):
    /// when the nearest bone is hidden, the next visible one heats the vertex.
    #[default]
    NearestVisible,
    /// Pinocchio's code: only the nearest bone(s) are candidates; when hidden, the vertex
    /// gets no heat and takes its weights from diffusion alone.
    NearestIfVisible,
}

/// For each vertex, the nearest bone(s) it sees under `rule`, or `None` if it sees none.
/// `shortest` is [`shortest_edges`].
#[allow(clippy::too_many_arguments)]
pub fn nearest_visible_bones(
    positions: &[DVec3],
    normals: &[DVec3],
    shortest: &[f64],
    bvh: &TriangleBvh,
    bones: &[Bone],
    tolerance: f64,
    flip: bool,
    rule: VisibilityRule,
) -> Vec<Option<SeenBones>> {
    let mut order: Vec<(f64, usize)> = Vec::with_capacity(bones.len());
    positions
        .iter()
        .zip(normals)
        .enumerate()
        .map(|(v, (&pos, &normal))| {
            order.clear();
            order.extend(
                bones
                    .iter()
                    .enumerate()
                    .map(|(b, bone)| (bone.distance(pos), b)),
            );
            order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut seen: Option<SeenBones> = None;
            let nearest = order.first().map_or(0.0, |o| o.0);
            for &(d, b) in &order {
                if rule == VisibilityRule::NearestIfVisible && d > nearest * (1.0 + TIE_RELATIVE) {
                    break;
                }
                if let Some(s) = &seen
                    && d > s.distance * (1.0 + TIE_RELATIVE)
                {
                    break;
                }
                let p = bones[b].closest_point(pos);
                let out = pos - p;
                let in_cone = out.dot(normal) >= CONE_COS * out.length();
                let step = START_STEP * shortest[v];
                if in_cone && segment_stays_inside(bvh, pos, p, step, tolerance, flip) {
                    match &mut seen {
                        Some(s) => s.bones.push(b),
                        None => {
                            seen = Some(SeenBones {
                                distance: d,
                                bones: vec![b],
                            })
                        }
                    }
                }
            }
            if let Some(s) = &mut seen {
                s.bones.sort_unstable();
            }
            seen
        })
        .collect()
}

/// The nearest bone(s) to `p`, visible or not (the fallback for a component that sees none).
pub fn nearest_bones(p: DVec3, bones: &[Bone]) -> SeenBones {
    let distance = bones
        .iter()
        .map(|b| b.distance(p))
        .fold(f64::INFINITY, f64::min);
    SeenBones {
        distance,
        bones: (0..bones.len())
            .filter(|&b| bones[b].distance(p) <= distance * (1.0 + TIE_RELATIVE))
            .collect(),
    }
}

/// Whether `p` is inside the closed mesh: the winding number along a ray, by majority over
/// three rays in unrelated directions (a ray through an edge can miscount).
pub fn is_inside(bvh: &TriangleBvh, p: DVec3, flip: bool) -> bool {
    const DIRECTIONS: [DVec3; 3] = [
        DVec3::new(0.5377, 0.8319, 0.1369),
        DVec3::new(-0.6813, 0.1024, 0.7249),
        DVec3::new(0.1133, -0.6439, -0.7566),
    ];
    let inside_votes = DIRECTIONS
        .iter()
        .filter(|&&dir| {
            let winding: i32 = merged(bvh.hits(p, dir, f64::INFINITY), 1.0)
                .iter()
                .map(|h| exit_sign(h, flip))
                .sum();
            winding > 0
        })
        .count();
    inside_votes >= 2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Axis-aligned box `[-1, 1]^3`, faces counter-clockwise seen from outside.
    fn cube() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let positions = (0..8)
            .map(|i| {
                DVec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                )
            })
            .collect();
        let quads = [
            [0, 2, 3, 1], // -z
            [4, 5, 7, 6], // +z
            [0, 1, 5, 4], // -y
            [2, 6, 7, 3], // +y
            [0, 4, 6, 2], // -x
            [1, 3, 7, 5], // +x
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (positions, triangles)
    }

    #[test]
    fn closest_point_clamps_to_the_ends() {
        let b = Bone {
            head: DVec3::ZERO,
            tail: DVec3::X,
        };
        assert_eq!(
            b.closest_point(DVec3::new(0.5, 2.0, 0.0)),
            DVec3::new(0.5, 0.0, 0.0)
        );
        assert_eq!(b.closest_point(DVec3::new(-3.0, 1.0, 0.0)), DVec3::ZERO);
        assert_eq!(b.closest_point(DVec3::new(4.0, 1.0, 0.0)), DVec3::X);
        assert!((b.distance(DVec3::new(4.0, 4.0, 0.0)) - 5.0).abs() < 1e-15);
    }

    #[test]
    fn cube_normals_point_outward_along_the_diagonals() {
        let (p, t) = cube();
        for (pos, n) in p.iter().zip(vertex_normals(&p, &t, false)) {
            assert!(n.dot(pos.normalize()) > 0.5);
        }
    }

    #[test]
    fn centre_is_inside_and_far_point_is_not() {
        let (p, t) = cube();
        let bvh = TriangleBvh::new(&p, &t);
        assert!(is_inside(&bvh, DVec3::new(0.1, -0.2, 0.3), false));
        assert!(!is_inside(&bvh, DVec3::new(3.0, 0.0, 0.0), false));
        // A flipped mesh with `flip` gives the same answer.
        let flipped: Vec<[u32; 3]> = t.iter().map(|t| [t[0], t[2], t[1]]).collect();
        let bvh = TriangleBvh::new(&p, &flipped);
        assert!(is_inside(&bvh, DVec3::new(0.1, -0.2, 0.3), true));
    }

    #[test]
    fn segment_from_a_corner_to_the_centre_stays_inside() {
        let (p, t) = cube();
        let bvh = TriangleBvh::new(&p, &t);
        assert!(segment_stays_inside(
            &bvh,
            p[0],
            DVec3::ZERO,
            1e-3,
            0.0,
            false
        ));
    }

    #[test]
    fn segment_through_the_opposite_face_leaves_unless_within_tolerance() {
        let (p, t) = cube();
        let bvh = TriangleBvh::new(&p, &t);
        // From corner 0 (-1,-1,-1) to a point 0.1 beyond the +x face.
        let target = DVec3::new(1.1, 0.0, 0.0);
        assert!(!segment_stays_inside(&bvh, p[0], target, 1e-3, 0.05, false));
        assert!(segment_stays_inside(&bvh, p[0], target, 1e-3, 0.2, false));
    }

    #[test]
    fn segment_leaving_through_a_face_at_its_start_is_outside_from_the_start() {
        // From the cube corner (-1,-1,-1) down through the -z face at once: however close the
        // target is to the surface, the whole segment is outside.
        let (p, t) = cube();
        let bvh = TriangleBvh::new(&p, &t);
        let target = DVec3::new(-0.9, -0.9, -1.05);
        assert!(!segment_stays_inside(&bvh, p[0], target, 1e-3, 0.05, false));
        assert!(segment_stays_inside(&bvh, p[0], target, 1e-3, 0.2, false));
    }
}
