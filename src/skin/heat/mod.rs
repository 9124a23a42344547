//! Automatic skinning weights by bone heat diffusion (Baran and Popović 2007, §4), a drop-in for
//! Pinocchio's `attachment.out`. docs/weights.md describes the method and its robustness rules.
//!
//! For each bone `i`, `(-Δ + H) w_i = H p_i` over the mesh vertices, where `Δ` is the cotangent
//! Laplacian, `H_jj = c / d_j²` with `d_j` the distance from vertex `j` to the nearest bone
//! visible from it, and `p_i(j)` says whether that bone is `i`. The matrix is shared by all
//! bones: one sparse Cholesky factorisation, one solve per bone. The weights are then clamped
//! to `[0, 1]`, each row normalised to sum 1, and rounded to 4 decimals like Pinocchio's.
//!
//! The input is plain slices (positions, triangles, joints and parents), so the algorithm
//! knows nothing of file formats.

pub mod cholesky;
pub mod diffusion;
pub mod laplacian;
pub mod visibility;

use crate::mesh::bvh::TriangleBvh;
use crate::mesh::weld::{repeated_faces, weld_exact};
use crate::mesh::{MeshError, signed_volume, topology};
use glam::DVec3;
use laplacian::CotangentLaplacian;
use std::fmt;
use std::time::{Duration, Instant};
use visibility::{Bone, SeenBones};

pub use visibility::VisibilityRule;

/// Pinocchio's visibility tolerance, 0.002 in its normalised frame where the longest side of
/// the bounding box is 0.9: a segment may poke this far outside the mesh.
const EXCURSION_PER_LONGEST_SIDE: f64 = 0.002 / 0.9;

/// Distances to bones are floored at this fraction of the bounding-box diagonal, so that a
/// vertex lying on a bone gets a large but finite `H` (Pinocchio adds 1e-8 in its frame).
const DISTANCE_FLOOR_PER_DIAGONAL: f64 = 1e-6;

/// How the weights are computed.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatOptions {
    /// `c` in `H_jj = c / d_j²`: larger values bind vertices more tightly to their nearest
    /// visible bone. 1 by default.
    pub stiffness: f64,
    /// Accept a mesh with holes (boundary edges) instead of failing. Visibility then sees
    /// through the holes; the Laplacian treats the boundary as insulated.
    pub allow_open: bool,
    /// Which bone heats a vertex whose nearest bone it cannot see.
    pub visibility: VisibilityRule,
}

impl Default for HeatOptions {
    fn default() -> Self {
        HeatOptions {
            stiffness: 1.0,
            allow_open: false,
            visibility: VisibilityRule::NearestVisible,
        }
    }
}

/// Why no weights could be computed. Vertex indices are 0-based positions of the input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HeatError {
    /// The mesh itself (`mesh::MeshError`); an open mesh says what bone heat needs.
    #[error("{}{}", .0, heat_needs(.0))]
    Mesh(#[from] MeshError),
    #[error("the rig has {joints} joint(s); bone heat needs at least 2 (one bone)")]
    TooFewJoints { joints: usize },
    #[error("the rig has {joints} joint positions but {parents} parent entries")]
    ParentCountMismatch { joints: usize, parents: usize },
    #[error(
        "joint {joint} has parent {parent:?}; every joint but 0 needs an existing parent other than itself"
    )]
    BadParent { joint: usize, parent: Option<usize> },
    #[error("joint {joint} is not finite ({value})")]
    NonFiniteJoint { joint: usize, value: DVec3 },
    #[error(
        "stiffness must be a positive finite number small enough that c / d² stays finite, found {0}"
    )]
    BadStiffness(f64),
    #[error(
        "the rig lies outside the mesh: {detail} (is skeleton.out for this mesh, in its coordinates?)"
    )]
    RigOutsideMesh { detail: String },
    #[error("the heat system could not be solved: {0}")]
    Solve(String),
}

/// What bone heat needs of a mesh that the bare fact of [`MeshError`] does not say.
fn heat_needs(e: &MeshError) -> &'static str {
    match e {
        MeshError::OpenMesh { .. } => {
            "; bone heat needs a closed surface to tell the inside of the mesh from the outside \
             (close the holes, or pass --allow-open to see through them)"
        }
        _ => "",
    }
}

/// Something the computation worked around; the weights are still usable.
#[derive(Debug, Clone, PartialEq)]
pub enum HeatWarning {
    /// Positions used by no triangle: they get no weight row (as in Pinocchio).
    UnreferencedPositions { count: usize },
    /// Vertices at exactly the place of another (a mesh split at its seams, a triangle soup),
    /// joined for the diffusion; each keeps its own row, a copy of its twin's.
    Welded { joined: usize },
    /// Faces wound against their neighbours, turned round with their piece
    /// (`topology::consistently_wound`).
    Rewound { flipped: usize },
    /// Faces with the same three corners as an earlier one (the back of a double-sided face),
    /// left out: the face counts once.
    RepeatedFaces { count: usize },
    /// Triangles with a repeated corner index, dropped before anything else; a vertex used
    /// only by such triangles takes its nearest bone(s).
    RepeatedCornerTriangles { count: usize, first: usize },
    /// Zero-area triangles: no cotangents, a small fixed edge weight instead.
    DegenerateTriangles { count: usize, first: usize },
    /// The faces wind clockwise seen from outside (negative volume); normals were flipped.
    InwardFacing,
    /// The mesh has several connected components; each diffuses its own heat.
    SeveralComponents { count: usize },
    /// A component in which no vertex sees a bone; its vertices take heat from their nearest
    /// bone regardless of visibility.
    ComponentSeesNoBone {
        first_position: usize,
        vertices: usize,
    },
    /// Joints that are outside the mesh.
    JointsOutside { joints: Vec<usize> },
    /// Small pieces (eyes, teeth) took their weights from the nearest body surface.
    SmallPiecesAdopted { pieces: usize, vertices: usize },
    /// Edges of three or more triangles (a fin, a skirt sewn onto a waist): the Laplacian
    /// sums their triangles' cotangents as on any edge. `first` in input numbering.
    NonManifoldAccepted { edges: usize, first: [u32; 2] },
    /// Open mesh accepted because of [`HeatOptions::allow_open`].
    OpenMeshAccepted { boundary_edges: usize },
    /// The cotangent system failed to factor (rounding on an extreme mesh; in exact
    /// arithmetic it is positive definite); it was solved again with the negative
    /// (non-Delaunay) edge weights set to zero, which makes it an M-matrix.
    NegativeWeightsClamped { edges: usize },
}

impl fmt::Display for HeatWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HeatWarning::UnreferencedPositions { count } => write!(
                f,
                "{count} position(s) are used by no triangle and get no weight row"
            ),
            HeatWarning::RepeatedFaces { count } => write!(
                f,
                "{count} face(s) have the same corners as another (the back of a double-sided \
                 face); each such face counts once"
            ),
            HeatWarning::Rewound { flipped } => write!(
                f,
                "{flipped} face(s) were wound against their neighbours; turned round to agree \
                 with the rest of their piece"
            ),
            HeatWarning::Welded { joined } => write!(
                f,
                "{joined} vertex(es) lie exactly where another does (a mesh split at its seams, \
                 or a triangle soup); joined for the heat diffusion, each keeps its own weight row"
            ),
            HeatWarning::RepeatedCornerTriangles { count, first } => write!(
                f,
                "{count} triangle(s) repeat a corner (the first is triangle {first}); dropped \
                 (a vertex used only by them takes its nearest bone)"
            ),
            HeatWarning::DegenerateTriangles { count, first } => write!(
                f,
                "{count} triangle(s) have zero area (the first is triangle {first}); they couple \
                 their corners with a small fixed weight instead of cotangents"
            ),
            HeatWarning::InwardFacing => write!(
                f,
                "the faces wind clockwise seen from outside; normals were flipped"
            ),
            HeatWarning::SeveralComponents { count } => write!(
                f,
                "the mesh has {count} connected components; heat does not flow between them"
            ),
            HeatWarning::ComponentSeesNoBone {
                first_position,
                vertices,
            } => write!(
                f,
                "no vertex of the {vertices}-vertex component containing position \
                 {first_position} sees a bone; it takes heat from the nearest bones regardless \
                 of visibility"
            ),
            HeatWarning::JointsOutside { joints } => {
                write!(f, "joint(s) {joints:?} lie outside the mesh")
            }
            HeatWarning::SmallPiecesAdopted { pieces, vertices } => write!(
                f,
                "{pieces} small piece(s) ({vertices} vertices: eyes, teeth and the like) take \
                 the weights of the nearest body surface"
            ),
            HeatWarning::NonManifoldAccepted { edges, first } => write!(
                f,
                "{edges} edge(s) are shared by three or more triangles (the first between \
                 vertices {} and {}, numbered as in the OBJ's `f` lines): heat flows across \
                 all of them",
                first[0] + 1,
                first[1] + 1
            ),
            HeatWarning::OpenMeshAccepted { boundary_edges } => write!(
                f,
                "the mesh is open ({boundary_edges} boundary edges); visibility sees through \
                 its holes"
            ),
            HeatWarning::NegativeWeightsClamped { edges } => write!(
                f,
                "the cotangent system was not positive definite; solved again with {edges} \
                 negative edge weight(s) set to zero"
            ),
        }
    }
}

/// Wall-clock time of each phase.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimings {
    /// Checks, compaction and edge/component analysis.
    pub topology: Duration,
    /// Cotangent weights and vertex areas.
    pub laplacian: Duration,
    /// BVH build, normals, inside tests and the nearest visible bone of every vertex.
    pub visibility: Duration,
    /// Assembly and sparse Cholesky factorisation.
    pub factorisation: Duration,
    /// All bones' triangular solves, then clamping, normalising and rounding.
    pub solves: Duration,
}

impl PhaseTimings {
    pub fn total(&self) -> Duration {
        self.topology + self.laplacian + self.visibility + self.factorisation + self.solves
    }
}

/// The weights, one row per referenced position (ascending position index, which is
/// Pinocchio's renumbering), one column per bone.
#[derive(Debug, Clone)]
pub struct BoneHeatWeights {
    /// Columns per row: joints - 1. Column `b` is the bone ending at joint `b + 1`.
    pub bones: usize,
    /// The position index of each row.
    pub rows: Vec<u32>,
    /// `rows.len() * bones`, row-major; every value a multiple of 1e-4 in `[0, 1]`.
    pub weights: Vec<f64>,
    /// Vertices that see no bone (their weights come from diffusion alone).
    pub unseen_vertices: usize,
    pub warnings: Vec<HeatWarning>,
    pub timings: PhaseTimings,
}

impl BoneHeatWeights {
    /// The weights of row `r` (the `r`-th referenced position).
    pub fn row(&self, r: usize) -> &[f64] {
        &self.weights[r * self.bones..(r + 1) * self.bones]
    }
}

/// The bones of a rig: bone `b` runs from joint `parent(b + 1)` to joint `b + 1`.
pub fn bones_of_rig(joints: &[DVec3], parents: &[Option<usize>]) -> Result<Vec<Bone>, HeatError> {
    if joints.len() != parents.len() {
        return Err(HeatError::ParentCountMismatch {
            joints: joints.len(),
            parents: parents.len(),
        });
    }
    if joints.len() < 2 {
        return Err(HeatError::TooFewJoints {
            joints: joints.len(),
        });
    }
    if let Some((joint, &value)) = joints.iter().enumerate().find(|(_, j)| !j.is_finite()) {
        return Err(HeatError::NonFiniteJoint { joint, value });
    }
    (1..joints.len())
        .map(|j| match parents[j] {
            Some(p) if p < joints.len() && p != j => Ok(Bone {
                head: joints[p],
                tail: joints[j],
            }),
            parent => Err(HeatError::BadParent { joint: j, parent }),
        })
        .collect()
}

/// Computes bone heat weights for the mesh (`positions`, counter-clockwise `triangles` of
/// position indices) and the rig (`joints` with `parents`, joint 0 the root).
pub fn bone_heat_weights(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    joints: &[DVec3],
    parents: &[Option<usize>],
    options: &HeatOptions,
) -> Result<BoneHeatWeights, HeatError> {
    let mut timings = PhaseTimings::default();
    let mut warnings = Vec::new();

    let clock = Instant::now();
    if !(options.stiffness.is_finite() && options.stiffness > 0.0) {
        return Err(HeatError::BadStiffness(options.stiffness));
    }
    let bones = bones_of_rig(joints, parents)?;
    // A mesh split at its seams (or a soup) diffuses as the closed body it draws; each of its
    // vertices still gets its own row, its joined copy's.
    let welded = weld_exact(positions, triangles);
    if let Some(w) = &welded {
        warnings.push(HeatWarning::Welded { joined: w.joined });
    }
    let working = welded.as_ref().map_or(triangles, |w| &w.triangles[..]);
    let joined = welded.as_ref().map_or(0, |w| w.joined);
    let mut mesh = CompactMesh::new(positions, working, joined, &mut warnings)?;
    if let Some((wound, flipped)) = topology::consistently_wound(&mesh.triangles) {
        mesh.triangles = wound;
        warnings.push(HeatWarning::Rewound { flipped });
    }
    let topology = checked_topology(&mesh, options.allow_open, &mut warnings)?;
    timings.topology = clock.elapsed();

    let clock = Instant::now();
    let laplacian = cotangent_laplacian(&mesh, &mut warnings);
    timings.laplacian = clock.elapsed();

    let clock = Instant::now();
    let visibility = Visibility::find(
        &mesh,
        &topology,
        &bones,
        joints,
        options.visibility,
        &mut warnings,
    )?;
    timings.visibility = clock.elapsed();

    let (mh, sources) = heat_sources(&mesh, &visibility, &laplacian.areas, options.stiffness)?;
    let solution = solve_diffusion(&laplacian, &mh, &sources, bones.len(), &mut warnings)?;
    timings.factorisation = solution.factorisation;
    let clock = Instant::now();
    let mut weights = solution.weights;
    for row in weights.chunks_mut(bones.len()) {
        finish_row(row);
    }
    adopt_small_pieces(&mesh, &topology, &mut weights, bones.len(), &mut warnings);
    timings.solves = solution.solves + clock.elapsed();
    let (rows, weights) = match &welded {
        None => (mesh.rows, weights),
        Some(w) => unweld_rows(triangles, &w.canonical, &mesh.rows, &weights, bones.len()),
    };

    Ok(BoneHeatWeights {
        bones: bones.len(),
        rows,
        weights,
        unseen_vertices: visibility.unseen_vertices,
        warnings,
        timings,
    })
}

/// The rows of every position a corner of `triangles` uses (ascending, as [`CompactMesh`]
/// numbers them), each a copy of the row of the position it was joined onto (`canonical`),
/// from the welded mesh's `rows` and `weights` (`bones` columns).
fn unweld_rows(
    triangles: &[[u32; 3]],
    canonical: &[u32],
    rows: &[u32],
    weights: &[f64],
    bones: usize,
) -> (Vec<u32>, Vec<f64>) {
    let mut used = vec![false; canonical.len()];
    for &v in triangles.iter().flatten() {
        used[v as usize] = true;
    }
    let mut out_rows = Vec::new();
    let mut out = Vec::new();
    for (v, _) in used.iter().enumerate().filter(|(_, u)| **u) {
        // Every corner's canonical position is a corner of the welded mesh, so it has a row.
        if let Ok(r) = rows.binary_search(&canonical[v]) {
            out_rows.push(v as u32);
            out.extend_from_slice(&weights[r * bones..(r + 1) * bones]);
        }
    }
    (out_rows, out)
}

/// A piece whose box diagonal is below this fraction of the largest piece's is small: an eye,
/// a tooth, a button (docs/weights.md, "Several pieces").
const SMALL_PIECE: f64 = 0.25;

/// Small pieces take their weights from the body: each vertex of a piece smaller than
/// [`SMALL_PIECE`] gets the rows of the nearest point of the large pieces' surface, blended by
/// that point's barycentric coordinates. Its own diffusion is too coarse to follow the body (an
/// eyeball would not turn with the head it sits in, teeth inside the jaw see no bone at all).
fn adopt_small_pieces(
    mesh: &CompactMesh,
    topology: &topology::Topology,
    weights: &mut [f64],
    bones: usize,
    warnings: &mut Vec<HeatWarning>,
) {
    if topology.components < 2 {
        return;
    }
    let mut boxes = vec![(DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)); topology.labels];
    for (v, &c) in topology.component_of_vertex.iter().enumerate() {
        let b = &mut boxes[c as usize];
        *b = (b.0.min(mesh.positions[v]), b.1.max(mesh.positions[v]));
    }
    let diagonal = |c: u32| {
        let b = boxes[c as usize];
        if b.0.x > b.1.x {
            0.0
        } else {
            (b.1 - b.0).length()
        }
    };
    let largest = (0..topology.components as u32)
        .map(diagonal)
        .fold(0.0, f64::max);
    let small = |v: usize| diagonal(topology.component_of_vertex[v]) < SMALL_PIECE * largest;
    let body: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .copied()
        .filter(|t| !small(t[0] as usize))
        .collect();
    let adopted: Vec<usize> = (0..mesh.positions.len()).filter(|&v| small(v)).collect();
    if adopted.is_empty() || body.is_empty() {
        return;
    }
    let bvh = TriangleBvh::new(&mesh.positions, &body);
    for &v in &adopted {
        let Some(near) = bvh.nearest(mesh.positions[v], f64::INFINITY) else {
            continue;
        };
        let corners = body[near.triangle as usize];
        let w = barycentric(bvh.corners(near.triangle), near.point);
        let mut row = vec![0.0; bones];
        for (k, &c) in corners.iter().enumerate() {
            let from = &weights[c as usize * bones..(c as usize + 1) * bones];
            for (r, f) in row.iter_mut().zip(from) {
                *r += w[k] * f;
            }
        }
        finish_row(&mut row);
        weights[v * bones..(v + 1) * bones].copy_from_slice(&row);
    }
    let mut pieces: Vec<u32> = adopted
        .iter()
        .map(|&v| topology.component_of_vertex[v])
        .collect();
    pieces.sort_unstable();
    pieces.dedup();
    warnings.push(HeatWarning::SmallPiecesAdopted {
        pieces: pieces.len(),
        vertices: adopted.len(),
    });
}

/// Barycentric coordinates of `p` (a point of the triangle) in triangle `c`, clamped to the
/// triangle and summing to 1; the first corner's for a degenerate triangle.
fn barycentric(c: &[DVec3; 3], p: DVec3) -> [f64; 3] {
    let (e0, e1, d) = (c[1] - c[0], c[2] - c[0], p - c[0]);
    let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
    let (d20, d21) = (d.dot(e0), d.dot(e1));
    let det = d00 * d11 - d01 * d01;
    if det.abs() < 1e-300 {
        return [1.0, 0.0, 0.0];
    }
    let b = ((d11 * d20 - d01 * d21) / det).clamp(0.0, 1.0);
    let g = ((d00 * d21 - d01 * d20) / det).clamp(0.0, 1.0);
    let sum = (b + g).max(1.0);
    let (b, g) = (b / sum, g / sum);
    [1.0 - b - g, b, g]
}

/// The mesh's topology, refused when the heat equation would be ill-posed on it: edges of
/// three or more triangles, holes (unless `allow_open`), inconsistent orientation.
fn checked_topology(
    mesh: &CompactMesh,
    allow_open: bool,
    warnings: &mut Vec<HeatWarning>,
) -> Result<topology::Topology, HeatError> {
    let topology = topology::analyse(mesh.positions.len(), &mesh.triangles);
    topology::check(&topology, allow_open)
        .map_err(|e| HeatError::Mesh(e.renumbered(|v| mesh.rows[v as usize])))?;
    if let Some(&edge) = topology.non_manifold_edges.first() {
        warnings.push(HeatWarning::NonManifoldAccepted {
            edges: topology.non_manifold_edges.len(),
            first: edge.map(|v| mesh.rows[v as usize]),
        });
    }
    if !topology.boundary_edges.is_empty() {
        warnings.push(HeatWarning::OpenMeshAccepted {
            boundary_edges: topology.boundary_edges.len(),
        });
    }
    if topology.components > 1 {
        warnings.push(HeatWarning::SeveralComponents {
            count: topology.components,
        });
    }
    Ok(topology)
}

/// The cotangent Laplacian, with a warning naming the first triangle too thin to contribute.
fn cotangent_laplacian(mesh: &CompactMesh, warnings: &mut Vec<HeatWarning>) -> CotangentLaplacian {
    let laplacian = CotangentLaplacian::new(&mesh.positions, &mesh.triangles);
    if let Some(&first) = laplacian.degenerate_triangles.first() {
        warnings.push(HeatWarning::DegenerateTriangles {
            count: laplacian.degenerate_triangles.len(),
            first: mesh.triangle_origin[first],
        });
    }
    laplacian
}

/// Which bones heat each vertex (docs/weights.md, "Visibility").
struct Visibility {
    /// The nearest bone(s) each vertex sees, or falls back to; `None`: no heat.
    seen: Vec<Option<SeenBones>>,
    /// Whether the vertex is in some kept triangle (coupled to the others by the Laplacian).
    coupled: Vec<bool>,
    /// Coupled vertices that see no bone before the fallbacks.
    unseen_vertices: usize,
}

impl Visibility {
    fn find(
        mesh: &CompactMesh,
        topology: &topology::Topology,
        bones: &[Bone],
        joints: &[DVec3],
        rule: VisibilityRule,
        warnings: &mut Vec<HeatWarning>,
    ) -> Result<Visibility, HeatError> {
        let flip = signed_volume(&mesh.positions, &mesh.triangles) < 0.0;
        if flip {
            warnings.push(HeatWarning::InwardFacing);
        }
        let bvh = TriangleBvh::new(&mesh.positions, &mesh.triangles);
        let (lo, hi) = bounding_box(&mesh.positions);
        let tolerance = EXCURSION_PER_LONGEST_SIDE * (hi - lo).max_element();
        check_joints_inside(&bvh, joints, flip, warnings)?;

        let normals = visibility::vertex_normals(&mesh.positions, &mesh.triangles, flip);
        let shortest = visibility::shortest_edges(&mesh.positions, &mesh.triangles);
        let mut seen = visibility::nearest_visible_bones(
            &mesh.positions,
            &normals,
            &shortest,
            &bvh,
            bones,
            tolerance,
            flip,
            rule,
        );
        // A vertex in no kept triangle (only in dropped ones) is decoupled from the rest: it
        // takes its nearest bone(s) outright (w = p, with any positive diagonal).
        let mut coupled = vec![false; seen.len()];
        for t in &mesh.triangles {
            for &v in t {
                coupled[v as usize] = true;
            }
        }
        let unseen_vertices = (0..seen.len())
            .filter(|&v| coupled[v] && seen[v].is_none())
            .count();
        if unseen_vertices == coupled.iter().filter(|c| **c).count() {
            return Err(HeatError::RigOutsideMesh {
                detail: "no vertex sees any bone from inside the mesh".to_string(),
            });
        }
        for (v, _) in coupled.iter().enumerate().filter(|(_, c)| !**c) {
            seen[v] = Some(visibility::nearest_bones(mesh.positions[v], bones));
        }
        heat_unseen_components(&mut seen, mesh, topology, bones, warnings);
        Ok(Visibility {
            seen,
            coupled,
            unseen_vertices,
        })
    }
}

/// Refuses a rig with no joint inside the mesh, and warns about the joints outside it.
fn check_joints_inside(
    bvh: &TriangleBvh,
    joints: &[DVec3],
    flip: bool,
    warnings: &mut Vec<HeatWarning>,
) -> Result<(), HeatError> {
    let outside: Vec<usize> = (0..joints.len())
        .filter(|&j| !visibility::is_inside(bvh, joints[j], flip))
        .collect();
    if outside.len() == joints.len() {
        return Err(HeatError::RigOutsideMesh {
            detail: format!("none of its {} joints is inside", joints.len()),
        });
    }
    if !outside.is_empty() {
        warnings.push(HeatWarning::JointsOutside { joints: outside });
    }
    Ok(())
}

/// A component where nobody sees a bone would make the system singular: its vertices fall
/// back to the nearest bones, visible or not, with one warning per such component.
fn heat_unseen_components(
    seen: &mut [Option<SeenBones>],
    mesh: &CompactMesh,
    topology: &topology::Topology,
    bones: &[Bone],
    warnings: &mut Vec<HeatWarning>,
) {
    let mut component_seen = vec![false; topology.labels];
    for (v, s) in seen.iter().enumerate() {
        if s.is_some() {
            component_seen[topology.component_of_vertex[v] as usize] = true;
        }
    }
    // One pass over the vertices, so a soup of many pieces stays linear: per unseen
    // component, its first vertex and its size, in order of the first vertex.
    let mut unseen_components: Vec<(usize, usize)> = Vec::new();
    let mut slot = vec![usize::MAX; topology.labels];
    for (v, s) in seen.iter_mut().enumerate() {
        let c = topology.component_of_vertex[v] as usize;
        if component_seen[c] {
            continue;
        }
        *s = Some(visibility::nearest_bones(mesh.positions[v], bones));
        if slot[c] == usize::MAX {
            slot[c] = unseen_components.len();
            unseen_components.push((v, 0));
        }
        unseen_components[slot[c]].1 += 1;
    }
    for (first, vertices) in unseen_components {
        warnings.push(HeatWarning::ComponentSeesNoBone {
            first_position: mesh.rows[first] as usize,
            vertices,
        });
    }
}

/// `H` (times the vertex areas) and the `p` vectors: heat c / d² towards the nearest visible
/// bone(s), shared equally among ties so that the p vectors sum to 1 at every heated vertex
/// (docs/weights.md, eq. 1).
#[allow(clippy::type_complexity)]
fn heat_sources(
    mesh: &CompactMesh,
    visibility: &Visibility,
    areas: &[f64],
    stiffness: f64,
) -> Result<(Vec<f64>, Vec<Vec<(usize, f64)>>), HeatError> {
    let (lo, hi) = bounding_box(&mesh.positions);
    let distance_floor = DISTANCE_FLOOR_PER_DIAGONAL * (hi - lo).length();
    let mh: Vec<f64> = visibility
        .seen
        .iter()
        .zip(areas)
        .zip(&visibility.coupled)
        .map(|((s, &area), &coupled)| match s {
            Some(_) if !coupled => 1.0,
            Some(SeenBones { distance, .. }) => {
                area * stiffness / distance.max(distance_floor).powi(2)
            }
            None => 0.0,
        })
        .collect();
    // A huge stiffness over a tiny distance overflows: refuse it rather than write zeros.
    if mh.iter().any(|h| !h.is_finite()) {
        return Err(HeatError::BadStiffness(stiffness));
    }
    let sources: Vec<Vec<(usize, f64)>> = visibility
        .seen
        .iter()
        .map(|s| match s {
            Some(s) => {
                let share = 1.0 / s.bones.len() as f64;
                s.bones.iter().map(|&b| (b, share)).collect()
            }
            None => Vec::new(),
        })
        .collect();
    Ok((mh, sources))
}

/// The diffusion solve; when the factorisation fails, once more with the Laplacian's
/// negative (obtuse) weights clamped to zero, with a warning.
fn solve_diffusion(
    laplacian: &CotangentLaplacian,
    mh: &[f64],
    sources: &[Vec<(usize, f64)>],
    bones: usize,
    warnings: &mut Vec<HeatWarning>,
) -> Result<diffusion::Solution, HeatError> {
    match diffusion::solve(laplacian, mh, sources, bones) {
        Ok(s) => Ok(s),
        Err(_) => {
            let edges = laplacian.negative_edges();
            let clamped = laplacian.without_negative_weights();
            let s = diffusion::solve(&clamped, mh, sources, bones)
                .map_err(|e| HeatError::Solve(format!("{e:?}")))?;
            warnings.push(HeatWarning::NegativeWeightsClamped { edges });
            Ok(s)
        }
    }
}

/// Clamps to `[0, 1]`, normalises to sum 1 (an all-zero row stays zero), and rounds to 4
/// decimals, half up, as Pinocchio's `floor(0.5 + w * 10000) / 10000`.
pub fn finish_row(row: &mut [f64]) {
    for w in row.iter_mut() {
        *w = if w.is_finite() {
            w.clamp(0.0, 1.0)
        } else {
            0.0
        };
    }
    let sum: f64 = row.iter().sum();
    for w in row.iter_mut() {
        if sum > 0.0 {
            *w /= sum;
        }
        *w = (0.5 + *w * 10_000.0).floor() / 10_000.0;
    }
}

/// The mesh restricted to referenced positions, without triangles that repeat a corner.
struct CompactMesh {
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    /// Input position index of each compact vertex (ascending).
    rows: Vec<u32>,
    /// Input triangle index of each compact triangle.
    triangle_origin: Vec<usize>,
}

impl CompactMesh {
    /// `joined`: how many referenced positions `triangles` no longer name, welded onto a twin.
    fn new(
        positions: &[DVec3],
        triangles: &[[u32; 3]],
        joined: usize,
        warnings: &mut Vec<HeatWarning>,
    ) -> Result<Self, HeatError> {
        let mut used = vec![false; positions.len()];
        let mut kept = Vec::with_capacity(triangles.len());
        let twice = repeated_faces(triangles);
        let mut doubled = 0;
        let mut repeated = Vec::new();
        for (index, t) in triangles.iter().enumerate() {
            for &v in t {
                if v as usize >= positions.len() {
                    return Err(MeshError::IndexOutOfRange {
                        triangle: index,
                        index: v,
                        count: positions.len(),
                    }
                    .into());
                }
            }
            // Every corner counts as referenced, as in the OBJ reader and in Pinocchio, so
            // that the rows line up with `ObjMesh::referenced`.
            for &v in t {
                used[v as usize] = true;
            }
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                repeated.push(index);
                continue;
            }
            // The back of a double-sided face (its copies joined): the face is kept once.
            if twice[index] {
                doubled += 1;
                continue;
            }
            kept.push(index);
        }
        if doubled > 0 {
            warnings.push(HeatWarning::RepeatedFaces { count: doubled });
        }
        if let Some(&first) = repeated.first() {
            warnings.push(HeatWarning::RepeatedCornerTriangles {
                count: repeated.len(),
                first,
            });
        }
        if kept.is_empty() {
            return Err(MeshError::EmptyMesh.into());
        }
        let mut row_of = vec![u32::MAX; positions.len()];
        let mut rows = Vec::new();
        for (p, _) in used.iter().enumerate().filter(|(_, u)| **u) {
            if !positions[p].is_finite() {
                return Err(MeshError::NonFinitePosition {
                    position: p,
                    value: positions[p],
                }
                .into());
            }
            row_of[p] = rows.len() as u32;
            rows.push(p as u32);
        }
        // Positions joined onto a twin are referenced, though no welded triangle names them.
        let unreferenced = positions.len().saturating_sub(rows.len() + joined);
        if unreferenced > 0 {
            warnings.push(HeatWarning::UnreferencedPositions {
                count: unreferenced,
            });
        }
        Ok(CompactMesh {
            positions: rows.iter().map(|&p| positions[p as usize]).collect(),
            triangles: kept
                .iter()
                .map(|&t| triangles[t].map(|v| row_of[v as usize]))
                .collect(),
            rows,
            triangle_origin: kept,
        })
    }
}

fn bounding_box(positions: &[DVec3]) -> (DVec3, DVec3) {
    positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finishing_a_row_clamps_normalises_and_rounds_to_4_decimals() {
        let mut row = [-0.2, 0.5, 0.25, 0.25];
        finish_row(&mut row);
        assert_eq!(row, [0.0, 0.5, 0.25, 0.25]);
        // 1/3 each -> 0.3333 (Pinocchio's rows sum to 1 +- 0.0005 for this reason).
        let mut row = [1.0, 1.0, 1.0];
        finish_row(&mut row);
        assert_eq!(row, [0.3333, 0.3333, 0.3333]);
        let mut row = [0.123_46, 0.876_54];
        finish_row(&mut row);
        assert_eq!(row, [0.1235, 0.8765]);
    }

    #[test]
    fn all_zero_row_stays_zero() {
        let mut row = [0.0, -1.0, f64::NAN];
        finish_row(&mut row);
        assert_eq!(row, [0.0, 0.0, 0.0]);
    }
}
