//! The mesh a skeleton is fitted into: checked (manifold, consistently oriented, one character
//! of one or more pieces, `pieces.rs`) and normalised into the unit cube, where every threshold of the fit is set (docs/rigging.md,
//! "Distance field").

use std::path::Path;

use glam::DVec3;

use super::error::FitError;
use super::pieces::{MeshFigures, orient_and_check, outer_triangles};
use crate::formats::ObjMesh;
use crate::mesh::weld::{repeated_faces, weld_exact};
use crate::mesh::{MeshError, topology};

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

/// A consistently oriented triangle mesh in the unit frame: one closed piece, or several
/// pieces, some with small holes, whose union is one character.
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
    /// Bounding box of the referenced positions, mesh coordinates; of the body's alone when
    /// sheets (hair cards) were left out.
    pub mesh_bounds: (DVec3, DVec3),
    /// The input wound its faces (of some piece) clockwise seen from outside; they were
    /// reversed.
    pub reversed: bool,
    /// The triangles that bound the union of the pieces, which the distance field is built
    /// from: `triangles` without those inside another piece (all of them for one piece).
    pub surface_triangles: Vec<[u32; 3]>,
    /// Pieces, holes and how open the mesh is, for the fit report.
    pub figures: MeshFigures,
    /// The positions of `surface_triangles` ([`FitMesh::surface_positions`]).
    surface_positions: Vec<DVec3>,
}

/// `triangles` without those that repeat a corner; an index out of range or no triangle left
/// is an error.
fn without_repeated_corners(
    count: usize,
    triangles: &[[u32; 3]],
) -> Result<Vec<[u32; 3]>, FitError> {
    let mut kept = Vec::with_capacity(triangles.len());
    for (index, t) in triangles.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v as usize >= count) {
            return Err(MeshError::IndexOutOfRange {
                triangle: index,
                index: v,
                count,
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
    Ok(kept)
}

impl FitMesh {
    /// Reads and checks an OBJ file.
    pub fn load(path: &Path) -> Result<FitMesh, FitError> {
        FitMesh::from_obj(&ObjMesh::load(path)?)
    }

    pub fn from_obj(obj: &ObjMesh) -> Result<FitMesh, FitError> {
        FitMesh::new(&obj.positions, &obj.triangles)
    }

    /// Checks `triangles` (indices into `positions`) and normalises. Exactly coincident
    /// vertices are joined first ([`weld_exact`]), then triangles that repeat a corner are
    /// dropped, as bone heat does both (docs/weights.md, "Robustness").
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<FitMesh, FitError> {
        // A mesh split at its seams is the closed body it draws (docs/rigging.md, "Several
        // pieces and open meshes").
        let welded = weld_exact(positions, triangles);
        let mut kept = without_repeated_corners(
            positions.len(),
            welded.as_ref().map_or(triangles, |w| &w.triangles[..]),
        )?;
        // A double-sided face (its copies joined) is kept once: the sheet it draws.
        let repeated = repeated_faces(&kept);
        let repeated_count = repeated.iter().filter(|&&r| r).count();
        if repeated_count > 0 {
            kept = kept
                .into_iter()
                .zip(repeated)
                .filter_map(|(t, r)| (!r).then_some(t))
                .collect();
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
        // A few faces wound against their neighbours are turned round with their piece (which
        // way the piece faces is `orient_and_check`'s); edges of three triangles are refused;
        // holes and several pieces are read through the winding number (docs/rigging.md,
        // "Several pieces and open meshes").
        let rewound = match topology::consistently_wound(&kept) {
            Some((wound, flipped)) => {
                kept = wound;
                flipped
            }
            None => 0,
        };
        let t = topology::analyse(unit.len(), &kept);
        topology::check(&t, true).map_err(|e| e.renumbered(|v| rows[v as usize]))?;
        let unit_height = ((hi.y - lo.y) * normalisation.scale).max(f64::MIN_POSITIVE);
        // Sheets (hair cards) bound nothing: the fit's surface is the other pieces' union.
        let (mut figures, sheet) = orient_and_check(&unit, &mut kept, &t, unit_height, &rows)?;
        let body: Vec<[u32; 3]> = kept
            .iter()
            .copied()
            .filter(|tri| !sheet[t.component_of_vertex[tri[0] as usize] as usize])
            .collect();
        let surface_triangles =
            outer_triangles(&unit, &body, figures.pieces - figures.sheet_pieces);
        figures.inner_triangles = body.len() - surface_triangles.len();
        figures.welded = welded.map_or(0, |w| w.joined);
        figures.rewound = rewound;
        figures.repeated_faces = repeated_count;
        let reversed = figures.reversed_pieces > 0;
        let mut on = vec![false; unit.len()];
        for &v in surface_triangles.iter().flatten() {
            on[v as usize] = true;
        }
        // With sheets left out, the unit frame is the body's: the fit sees the same body,
        // at the same scale, with hair cards or without (theirs may lie outside the cube).
        let (mut unit, mut normalisation, mut bounds) = (unit, normalisation, (lo, hi));
        if figures.sheet_pieces > 0 {
            let body = rows
                .iter()
                .zip(&on)
                .filter(|(_, on)| **on)
                .map(|(&p, _)| positions[p as usize]);
            let (lo, hi) = body.fold(
                (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(a, b), p| (a.min(p), b.max(p)),
            );
            normalisation = Normalisation::of_box(lo, hi);
            unit = rows
                .iter()
                .map(|&p| normalisation.to_unit(positions[p as usize]))
                .collect();
            bounds = (lo, hi);
        }
        let surface_positions = unit
            .iter()
            .zip(&on)
            .filter_map(|(&p, &on)| on.then_some(p))
            .collect();
        Ok(FitMesh {
            surface_positions,
            positions: unit,
            rows,
            triangles: kept,
            surface_triangles,
            figures,
            normalisation,
            mesh_bounds: bounds,
            reversed,
        })
    }

    /// The positions on the union's surface: those of `surface_triangles`, in order. A piece's
    /// vertices inside another piece (a body's inside a skirt, teeth inside a jaw) are not on
    /// it, nor a sheet's (a hair card's).
    pub fn surface_positions(&self) -> &[DVec3] {
        &self.surface_positions
    }

    /// Height of the bounding box (its y extent) in mesh units: joint errors are given as
    /// fractions of it.
    pub fn mesh_height(&self) -> f64 {
        self.mesh_bounds.1.y - self.mesh_bounds.0.y
    }
}
