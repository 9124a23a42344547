//! Why a skeleton could not be fitted. One plain enum for every stage of the fit, so each stage
//! adds its variants beside the others; vertex numbers in messages are 1-based, as in the OBJ's
//! `f` lines.

use glam::DVec3;

use crate::formats::FormatError;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error(transparent)]
    Format(#[from] FormatError),
    #[error("the mesh has no triangles")]
    EmptyMesh,
    #[error(
        "triangle {} refers to vertex {}, but there are only {count} vertices (numbered from 1)",
        triangle + 1,
        *index as u64 + 1
    )]
    IndexOutOfRange {
        triangle: usize,
        index: u32,
        count: usize,
    },
    #[error("vertex {} (numbered from 1) is not finite ({value})", position + 1)]
    NonFinitePosition { position: usize, value: DVec3 },
    #[error("all vertices of the mesh lie at one point: it has no size to fit a skeleton into")]
    PointMesh,
    #[error(
        "the mesh is open: {count} boundary edge(s), the first between vertices {} and {} (numbered as in the OBJ's `f` lines); \
         fitting a skeleton needs a closed surface to tell the inside of the mesh from the outside \
         (close the holes first, for example by making the mesh watertight)",
        edge[0] + 1, edge[1] + 1
    )]
    OpenMesh { count: usize, edge: [u32; 2] },
    #[error(
        "the mesh is not manifold: {count} edge(s) are shared by three or more triangles, the \
         first between vertices {} and {} (numbered as in the OBJ's `f` lines); inside and outside \
         are undefined there",
        edge[0] + 1, edge[1] + 1
    )]
    NonManifoldEdges { count: usize, edge: [u32; 2] },
    #[error(
        "the mesh is not consistently oriented: {count} edge(s) are traversed the same way by \
         both of their triangles, the first between vertices {} and {} (numbered as in the OBJ's \
         `f` lines; a flipped face)",
        edge[0] + 1, edge[1] + 1
    )]
    InconsistentOrientation { count: usize, edge: [u32; 2] },
    #[error(
        "the mesh has {count} separate pieces (vertex {} is in the first, vertex {} in another, \
         numbered as in the OBJ's `f` lines); a skeleton is fitted into one connected surface: \
         join the pieces or remove the loose ones",
        first[0] + 1, first[1] + 1
    )]
    SeveralComponents { count: usize, first: [u32; 2] },
    #[error(
        "no point inside the mesh lies deeper than {depth} of the unit cube the mesh is scaled \
         into: the mesh is too thin to fit a skeleton into"
    )]
    NoMedialSamples { depth: f64 },

    // The search half: the skeleton, the search and the weights.
    #[error(
        "the skeleton's joints all lie at one height: its rest pose has no up (Y) extent to \
         scale into the mesh (expected a character standing along +Y)"
    )]
    FlatSkeleton,
    #[error(
        "the skeleton has no feet: no leaf joint lies near the bottom of its rest pose, so it \
         has no legs to stand in the mesh (expected a character standing along +Y with its \
         legs down; pass the full skeleton, without --drop of the legs)"
    )]
    NoFeet,
    #[error(
        "no embedding places joint `{joint}`: every candidate position in the mesh was \
         rejected or costs more than the limit of 1.\n  {FIT_HINT}"
    )]
    NoEmbedding { joint: String },
    #[error(
        "the embedding search stopped after {nodes} nodes (its node budget) without placing \
         joint `{joint}`.\n  {FIT_HINT}"
    )]
    SearchNodeBudget { joint: String, nodes: usize },
    #[error(
        "the embedding search stopped after {seconds:.1} s (its time budget) and {nodes} nodes \
         without placing joint `{joint}`.\n  {FIT_HINT}"
    )]
    SearchTimeBudget {
        joint: String,
        seconds: f64,
        nodes: usize,
    },
    #[error(
        "--pin {joint}=...: the skeleton has no joint named `{joint}` and no joint of that \
         index; its joints are: {known}"
    )]
    UnknownPin { joint: String, known: String },
    #[error("computing bone heat weights for the fitted skeleton: {detail}")]
    Weights { detail: String },
}

/// What to try when the search fails.
pub const FIT_HINT: &str = "hint: --drop the bones of limbs the mesh does not have (e.g. \
    --drop lthumb,rthumb), use a closed mesh of one piece standing along +Y and facing +Z, and a \
    skeleton in the mesh's proportions (its rest pose's limbs as long, relative to its height, as \
    the mesh's)";
