//! Mesh geometry shared by skeleton fitting (`fit`), bone heat (`skin::heat`) and the loaders:
//! a triangle BVH (ray hits and nearest points), the edge and component structure of a mesh,
//! its signed volume, the generalised winding number, exactly coincident vertices joined, and the one error type for a mesh whose
//! topology or numbers cannot be used. Pure CPU, f64; it knows nothing of skeletons or files.

pub mod bvh;
pub mod error;
pub mod topology;
pub mod volume;
pub mod weld;
pub mod winding;

pub use error::MeshError;
pub use volume::signed_volume;
