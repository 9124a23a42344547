//! One error type for a mesh that cannot be used as a surface: what `fit`, `skin::heat` and the
//! loaders all check. The messages state the fact; each caller's own error wraps it and says
//! what it needed the mesh for (bone heat, fitting). Vertex numbers in messages are 1-based, as
//! in the OBJ's `f` lines.

use glam::DVec3;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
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
    #[error(
        "the mesh is open: {count} boundary edge(s), the first between vertices {} and {} \
         (numbered as in the OBJ's `f` lines)",
        edge[0] + 1, edge[1] + 1
    )]
    OpenMesh { count: usize, edge: [u32; 2] },
    #[error(
        "the mesh is not consistently oriented: {count} edge(s) are traversed the same way by \
         both of their triangles, the first between vertices {} and {} (numbered as in the OBJ's \
         `f` lines; a flipped face)",
        edge[0] + 1, edge[1] + 1
    )]
    InconsistentOrientation { count: usize, edge: [u32; 2] },
}

impl MeshError {
    /// The same error with its vertex numbers mapped by `row` (from a compacted mesh's
    /// numbering back to the input's).
    pub fn renumbered(self, row: impl Fn(u32) -> u32) -> MeshError {
        match self {
            MeshError::OpenMesh { count, edge } => MeshError::OpenMesh {
                count,
                edge: edge.map(row),
            },
            MeshError::InconsistentOrientation { count, edge } => {
                MeshError::InconsistentOrientation {
                    count,
                    edge: edge.map(row),
                }
            }
            other => other,
        }
    }
}
