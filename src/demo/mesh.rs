//! The demo character's mesh: the implicit body polygonised with surface nets, in ASF units.

use super::body_plan::METRES_PER_ASF_UNIT;
use super::body_shape::BodyShape;
use super::surface_nets::{Grid, PolygoniseError, TriangleMesh, polygonise};

/// Grid spacing in metres: about 1 cm gives 20 thousand vertices and a hand 3-4 cells thick.
pub const CELL_METRES: f64 = 0.0105;

/// The body, in ASF units (metres / `METRES_PER_ASF_UNIT`), root at the origin like the rest
/// skeleton it was built around.
pub fn body_mesh(shape: &BodyShape) -> Result<TriangleMesh, PolygoniseError> {
    shape_mesh(shape, CELL_METRES)
}

/// Any shape polygonised on a grid of `cell` metres, in ASF units like [`body_mesh`]: the
/// variants' small extra pieces (eyes, teeth) need a finer grid than the body.
pub fn shape_mesh(shape: &BodyShape, cell: f64) -> Result<TriangleMesh, PolygoniseError> {
    let (lo, hi) = shape.bounds();
    let grid = Grid::covering(lo, hi, cell, 3);
    let samples = shape.sample(&grid);
    let mut mesh = polygonise(&grid, &samples, &|p| shape.value(p))?;
    for p in &mut mesh.positions {
        *p /= METRES_PER_ASF_UNIT;
    }
    Ok(mesh)
}
