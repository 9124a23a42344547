//! Why a skeleton could not be fitted. One plain enum for every stage of the fit, so each stage
//! adds its variants beside the others; vertex numbers in messages are 1-based, as in the OBJ's
//! `f` lines.

use crate::formats::FormatError;
use crate::mesh::MeshError;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error(transparent)]
    Format(#[from] FormatError),
    /// The mesh itself (`mesh::MeshError`); an open mesh says what fitting needs.
    #[error("{}{}", .0, fit_needs(.0))]
    Mesh(#[from] MeshError),
    #[error("all vertices of the mesh lie at one point: it has no size to fit a skeleton into")]
    PointMesh,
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

/// What fitting needs of a mesh that the bare fact of [`MeshError`] does not say.
fn fit_needs(e: &MeshError) -> &'static str {
    match e {
        MeshError::OpenMesh { .. } => {
            "; fitting a skeleton needs a closed surface to tell the inside of the mesh from the \
             outside (close the holes first, for example by making the mesh watertight)"
        }
        _ => "",
    }
}

/// What to try when the search fails.
pub const FIT_HINT: &str = "hint: --drop the bones of limbs the mesh does not have (e.g. \
    --drop lthumb,rthumb), use a closed mesh of one piece standing along +Y and facing +Z, and a \
    skeleton in the mesh's proportions (its rest pose's limbs as long, relative to its height, as \
    the mesh's)";
