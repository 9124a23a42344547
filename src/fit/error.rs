//! Why a skeleton could not be fitted. One plain enum for every stage of the fit, so each stage
//! adds its variants beside the others; vertex numbers in messages are 1-based, as in the OBJ's
//! `f` lines.

use crate::formats::FormatError;
use crate::mesh::MeshError;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error(transparent)]
    Format(#[from] FormatError),
    /// The mesh itself (`mesh::MeshError`): holes are read through, so never `OpenMesh`.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("all vertices of the mesh lie at one point: it has no size to fit a skeleton into")]
    PointMesh,
    #[error(
        "the mesh encloses no volume: it is a flat sheet (or an open surface with no inside), \
         and a skeleton is fitted into a body; use a closed character mesh"
    )]
    FlatSheet,
    #[error(
        "the mesh's largest piece (the one holding vertex {}, numbered as in the OBJ's `f` \
         lines) is flat and encloses no volume{}: a skeleton is fitted into a character's body; \
         remove that piece and fit the character alone",
        vertex + 1,
        if *horizontal { ", lying level like a floor" } else { "" }
    )]
    FlatLargestPiece { vertex: u32, horizontal: bool },
    #[error(
        "the mesh holds {count} separate groups of pieces of similar size (vertex {} is in one, \
         vertex {} in another, numbered as in the OBJ's `f` lines): it looks like several \
         characters side by side; fit one character at a time (one character per OBJ file)",
        first[0] + 1, first[1] + 1
    )]
    SeveralCharacters { count: usize, first: [u32; 2] },
    #[error(
        "the mesh seems to stand along {axis}, not +Y: its y extent is only {:.0} % of its \
         largest (along {axis}); a skeleton is fitted standing along +Y, so pass \
         `--up {axis}` (or `--up -{axis}` if the head is at the low end) to `rig`, and the same \
         to whatever renders the rig",
        height * 100.0
    )]
    LyingDown { axis: &'static str, height: f64 },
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
        "no embedding places joint `{joint}`: the mesh's inside falls into {parts} parts that \
         no path of medial spheres joins (largest first, in mesh coordinates: {described}), and a skeleton's joints must all lie in \
         one connected inside. Pieces that only nearly touch (rigid parts with gaps between \
         them) and limbs thinner than {thinnest:.3} mesh units (no medial sphere fits them) \
         split it.\n  hint: join the pieces (weld or overlap them, close the gaps) and thicken \
         the thin limbs, or fit a joined copy of the character"
    )]
    InsideInParts {
        joint: String,
        parts: usize,
        /// The largest parts' boxes, in mesh coordinates.
        described: String,
        /// The thinnest limb a sphere fits, in mesh units: twice the smallest sphere radius.
        thinnest: f64,
    },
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
    --drop lthumb,rthumb), use a mesh of one character standing along +Y and facing +Z, and a \
    skeleton in the mesh's proportions (its rest pose's limbs as long, relative to its height, as \
    the mesh's)";
