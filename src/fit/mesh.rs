//! The mesh a skeleton is fitted into: checked (closed, consistently oriented, one piece) and
//! normalised into the unit cube, where every threshold of the fit is set (docs/rigging.md,
//! "Distance field").

use std::path::Path;

use glam::DVec3;

use super::error::FitError;
use crate::formats::ObjMesh;
use crate::mesh::{MeshError, signed_volume, topology};

/// The largest bounding-box extent in the unit frame, and where the box is centred there.
pub const UNIT_EXTENT: f64 = 0.9;
pub const UNIT_CENTRE: DVec3 = DVec3::splat(0.5);

/// The uniform scale and translation between mesh coordinates and the unit frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalisation {
    /// Centre of the mesh's bounding box, mesh coordinates.
    pub centre: DVec3,
    /// Unit-frame lengths per mesh length.
    pub scale: f64,
}

impl Normalisation {
    /// Maps the box `[lo, hi]` so that its largest extent is [`UNIT_EXTENT`], centred at
    /// [`UNIT_CENTRE`].
    pub fn of_box(lo: DVec3, hi: DVec3) -> Normalisation {
        Normalisation {
            centre: (lo + hi) * 0.5,
            scale: UNIT_EXTENT / (hi - lo).max_element(),
        }
    }

    pub fn to_unit(&self, p: DVec3) -> DVec3 {
        (p - self.centre) * self.scale + UNIT_CENTRE
    }

    pub fn to_mesh(&self, q: DVec3) -> DVec3 {
        (q - UNIT_CENTRE) / self.scale + self.centre
    }

    /// A length in the unit frame, in mesh units.
    pub fn length_to_mesh(&self, length: f64) -> f64 {
        length / self.scale
    }
}

/// A closed, consistently oriented, connected triangle mesh in the unit frame.
#[derive(Clone, Debug)]
pub struct FitMesh {
    /// The positions used by some triangle, in input order, mapped into the unit frame.
    pub positions: Vec<DVec3>,
    /// Input position index of each entry of `positions`.
    pub rows: Vec<u32>,
    /// The input's triangles without those that repeat a corner, as indices into `positions`,
    /// wound counter-clockwise seen from outside (reversed when the input wound them the other
    /// way).
    pub triangles: Vec<[u32; 3]>,
    pub normalisation: Normalisation,
    /// Bounding box of the referenced positions, mesh coordinates.
    pub mesh_bounds: (DVec3, DVec3),
    /// The input wound its faces clockwise seen from outside; they were reversed.
    pub reversed: bool,
}

impl FitMesh {
    /// Reads and checks an OBJ file.
    pub fn load(path: &Path) -> Result<FitMesh, FitError> {
        FitMesh::from_obj(&ObjMesh::load(path)?)
    }

    pub fn from_obj(obj: &ObjMesh) -> Result<FitMesh, FitError> {
        FitMesh::new(&obj.positions, &obj.triangles)
    }

    /// Checks `triangles` (indices into `positions`) and normalises. Triangles that repeat a
    /// corner are dropped first, as bone heat drops them (docs/weights.md, "Robustness").
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<FitMesh, FitError> {
        let mut kept = Vec::with_capacity(triangles.len());
        for (index, t) in triangles.iter().enumerate() {
            if let Some(&v) = t.iter().find(|&&v| v as usize >= positions.len()) {
                return Err(MeshError::IndexOutOfRange {
                    triangle: index,
                    index: v,
                    count: positions.len(),
                }
                .into());
            }
            if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                kept.push(*t);
            }
        }
        if kept.is_empty() {
            return Err(MeshError::EmptyMesh.into());
        }
        let mut used = vec![false; positions.len()];
        for t in &kept {
            for &v in t {
                used[v as usize] = true;
            }
        }
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for (position, &value) in positions.iter().enumerate().filter(|(i, _)| used[*i]) {
            if !value.is_finite() {
                return Err(MeshError::NonFinitePosition { position, value }.into());
            }
            lo = lo.min(value);
            hi = hi.max(value);
        }
        if (hi - lo).max_element() <= 0.0 {
            return Err(FitError::PointMesh);
        }
        check_topology(positions.len(), &kept)?;

        let normalisation = Normalisation::of_box(lo, hi);
        let mut row_of = vec![u32::MAX; positions.len()];
        let mut rows = Vec::new();
        for (p, _) in used.iter().enumerate().filter(|(_, u)| **u) {
            row_of[p] = rows.len() as u32;
            rows.push(p as u32);
        }
        let unit: Vec<DVec3> = rows
            .iter()
            .map(|&p| normalisation.to_unit(positions[p as usize]))
            .collect();
        for t in &mut kept {
            *t = t.map(|v| row_of[v as usize]);
        }
        let reversed = signed_volume(&unit, &kept) < 0.0;
        if reversed {
            for t in &mut kept {
                t.swap(1, 2);
            }
        }
        Ok(FitMesh {
            positions: unit,
            rows,
            triangles: kept,
            normalisation,
            mesh_bounds: (lo, hi),
            reversed,
        })
    }

    /// Height of the bounding box (its y extent) in mesh units: joint errors are given as
    /// fractions of it.
    pub fn mesh_height(&self) -> f64 {
        self.mesh_bounds.1.y - self.mesh_bounds.0.y
    }
}

/// The checks of bone heat (`mesh::topology::check`), with several pieces an error too: a
/// skeleton lies in one body.
fn check_topology(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<(), FitError> {
    let t = topology::analyse(vertex_count, triangles);
    topology::check(&t, false)?;
    if t.components > 1 {
        let first_of = |label: u32| {
            t.component_of_vertex
                .iter()
                .position(|&c| c == label)
                .unwrap_or(0) as u32
        };
        return Err(FitError::SeveralComponents {
            count: t.components,
            first: [first_of(0), first_of(1)],
        });
    }
    Ok(())
}
