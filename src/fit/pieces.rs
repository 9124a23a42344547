//! Production meshes: a character made of several closed pieces (body, eyes, teeth, a hat) or
//! with small holes (an open neck seam, a missing face). The skeleton is fitted into the union
//! of the pieces, whose inside the generalised winding number of all of them decides
//! (docs/rigging.md, "Several pieces and open meshes"). What truly cannot be fitted is refused:
//! a flat sheet, a mesh whose largest piece is flat (a floor), and several characters side by
//! side.

use glam::DVec3;

use super::error::FitError;
use crate::mesh::bvh::TriangleBvh;
use crate::mesh::topology::Topology;
use crate::mesh::winding::WindingNumber;

/// How the mesh is made, for the report (`FitMesh::figures`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshFigures {
    /// Connected pieces with a triangle.
    pub pieces: usize,
    /// Pieces with at least one boundary edge.
    pub open_pieces: usize,
    /// Of those, sheets (open, enclosing no volume: hair cards) and garments (open pieces a
    /// larger piece passes through: a dress), left out of the fit.
    pub sheet_pieces: usize,
    /// Of the sheets, the garments.
    pub garment_pieces: usize,
    /// Pieces whose faces wound clockwise seen from outside; they were turned outward.
    pub reversed_pieces: usize,
    /// Edges used by one triangle only.
    pub boundary_edges: usize,
    /// Edges used by three or more triangles (a fin, a skirt sewn onto a waist).
    pub non_manifold_edges: usize,
    /// Total length of those edges over the mesh height: how open the mesh is (0 when closed;
    /// a neck seam open all round, both sides, is about 0.4).
    pub boundary_length: f64,
    /// Triangles inside another piece (an eyeball's back, teeth in the jaw), left out of the
    /// distance field: the union's surface is what the skeleton is fitted into.
    pub inner_triangles: usize,
    /// Vertices at exactly the place of another (a mesh split at its seams, a triangle soup),
    /// joined before anything else (`mesh::weld`).
    pub welded: usize,
    /// Faces wound against their neighbours, turned round with their piece.
    pub rewound: usize,
    /// Faces with the same three corners as an earlier one (the back of a double-sided
    /// face), left out.
    pub repeated_faces: usize,
}

impl MeshFigures {
    /// One line on what the mesh is made of and what was mended, when it is anything but one
    /// closed, clean piece (the sheets have their own line).
    pub fn line(&self) -> Option<String> {
        let mut parts = Vec::new();
        if self.pieces > 1 {
            parts.push(format!("{} pieces", self.pieces));
        }
        if self.boundary_edges > 0 {
            parts.push(format!(
                "open: {} of its pieces, {} boundary edge(s), {:.2} of the height long (holes are read through)",
                self.open_pieces, self.boundary_edges, self.boundary_length
            ));
        }
        let mended = [
            (
                self.non_manifold_edges,
                "edge(s) of three or more triangles (fins, pieces sewn on), accepted",
            ),
            (
                self.welded,
                "vertex(es) lying exactly where another does (a mesh split at its UV or normal seams, or a triangle soup) joined, each keeping its row in attachment.out",
            ),
            (
                self.repeated_faces,
                "face(s) with the same corners as another (the back of a double-sided face) counted once",
            ),
            (
                self.rewound,
                "face(s) wound against their neighbours (flipped normals) turned round",
            ),
            (
                self.reversed_pieces,
                "piece(s) wound inside out turned outward",
            ),
        ];
        for (count, what) in mended {
            if count > 0 {
                parts.push(format!("{count} {what}"));
            }
        }
        (!parts.is_empty()).then(|| format!("the mesh: {}", parts.join("; ")))
    }
}

/// A group of pieces smaller than this fraction of the largest group (box diagonal) is an
/// accessory of the character; groups at least this large beside it are other characters.
const SIMILAR_GROUP: f64 = 0.5;
/// Boxes of pieces are grown by this fraction of the whole mesh's diagonal before testing
/// whether they touch: a hat floating a little above a head belongs to it.
const TOUCH_SLACK: f64 = 0.02;
/// A piece encloses no volume when |volume| is below this fraction of its box's largest
/// extent cubed (a unit cube's is 1, a human's about 0.02).
const FLAT_VOLUME: f64 = 1e-4;
/// Distance (unit frame) outside a triangle at which the winding number decides whether it
/// lies inside another piece; far below the distance field's tolerance of 0.003.
const INNER_PROBE: f64 = 1e-4;

/// Per piece (indexed by its label in the topology): its box, its signed volume (six times),
/// its first vertex, and whether it has a hole.
struct Piece {
    lo: DVec3,
    hi: DVec3,
    volume: f64,
    first: u32,
    open: bool,
}

impl Piece {
    fn diagonal(&self) -> f64 {
        (self.hi - self.lo).length()
    }

    /// Whether the piece encloses no volume ([`FLAT_VOLUME`] of its box's largest extent
    /// cubed).
    fn encloses_nothing(&self) -> bool {
        self.volume.abs() / 6.0 < FLAT_VOLUME * (self.hi - self.lo).max_element().powi(3)
    }
}

/// The pieces of `triangles` (unit frame positions), oriented outward one by one, checked, and
/// the figures, with per piece (by its label in `t`) whether it is a sheet: open and enclosing
/// no volume (a hair card, an eyelash strip, a one-sided cape), among pieces that do enclose
/// one. Sheets take no part in the fit's geometry: they bound nothing, and their vertices would
/// stand for extremities the body does not have; their vertices still get weights
/// (docs/weights.md). Reverses the triangles of inward pieces in place.
pub fn orient_and_check(
    positions: &[DVec3],
    triangles: &mut [[u32; 3]],
    t: &Topology,
    unit_height: f64,
    input_row: &[u32],
) -> Result<(MeshFigures, Vec<bool>), FitError> {
    let pieces = measure(positions, triangles, t);
    let mut figures = MeshFigures {
        pieces: pieces.len(),
        boundary_edges: t.boundary_edges.len(),
        non_manifold_edges: t.non_manifold_edges.len(),
        boundary_length: t
            .boundary_edges
            .iter()
            .map(|e| positions[e[0] as usize].distance(positions[e[1] as usize]))
            .sum::<f64>()
            / unit_height,
        ..MeshFigures::default()
    };
    let vertex = |p: &Piece| input_row[p.first as usize];
    let (lo, hi) = pieces.iter().fold(
        (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
        |(a, b), p| (a.min(p.lo), b.max(p.hi)),
    );
    let extent = (hi - lo).max_element();
    let total: f64 = pieces.iter().map(|p| p.volume.abs()).sum::<f64>() / 6.0;
    if total < FLAT_VOLUME * extent.powi(3) {
        return Err(FitError::FlatSheet);
    }
    let largest = (0..pieces.len())
        .max_by(|&a, &b| pieces[a].diagonal().total_cmp(&pieces[b].diagonal()))
        .unwrap_or(0);
    let big = &pieces[largest];
    if big.encloses_nothing() {
        let thin = (big.hi - big.lo).min_element();
        return Err(FitError::FlatLargestPiece {
            vertex: vertex(big),
            horizontal: (big.hi - big.lo).y <= thin,
        });
    }
    side_by_side(&pieces, (hi - lo).length(), &vertex)?;

    let mut sheets: Vec<bool> = pieces
        .iter()
        .map(|p| p.open && p.encloses_nothing())
        .collect();
    let worn = garments(positions, triangles, t, &pieces, &sheets);
    figures.garment_pieces = worn.iter().filter(|&&g| g).count();
    for (sheet, garment) in sheets.iter_mut().zip(&worn) {
        *sheet |= *garment;
    }
    figures.sheet_pieces = sheets.iter().filter(|&&s| s).count();
    for (label, piece) in pieces.iter().enumerate() {
        figures.open_pieces += usize::from(piece.open);
        if piece.volume < 0.0 {
            figures.reversed_pieces += 1;
            for tri in triangles.iter_mut() {
                if t.component_of_vertex[tri[0] as usize] == label as u32 {
                    tri.swap(1, 2);
                }
            }
        }
    }
    Ok((figures, sheets))
}

/// A character's height is at least this fraction of its largest extent (a T-pose's arm span
/// is about its height, a dog's length under twice its height); below it the mesh lies down.
const STANDING: f64 = 0.45;

/// Refuses a mesh (its bounding box's extent) that plainly lies along another axis than +Y,
/// naming that axis: a character to rig stands along +Y (after `--up`).
pub fn check_standing(extent: DVec3) -> Result<(), FitError> {
    let longest = extent.max_element();
    if extent.y >= STANDING * longest {
        return Ok(());
    }
    let axis = if extent.x >= extent.z { "x" } else { "z" };
    Err(FitError::LyingDown {
        axis,
        height: extent.y / longest,
    })
}

/// A larger piece passes through an open piece (a body through a dress or a jacket) when at
/// least this share of its vertices within the open piece's box lie inside the open piece, by
/// the open piece's own winding number, and at least [`WORN_MIN`] of them do.
const WORN_SHARE: f64 = 0.1;
const WORN_MIN: usize = 8;
/// Vertices of the larger piece tested per open piece, at most (an even stride through them).
const WORN_SAMPLES: usize = 2000;
/// ... and those vertices span at least this share of the open piece's box across the axis
/// the larger piece passes along (sveta in a dress: 0.62).
const WORN_FILL: f64 = 0.25;

/// Per piece: whether it is a garment, an open piece (not a sheet) that a larger piece passes
/// through, coming out of its box on both sides along one axis within its cross-section: a
/// dress or skirt with the legs below it and the torso above, a jacket, a sleeve. Its holes
/// read through would fill the space between it and the body, and the fit would find the legs
/// in the dress's walls; so, as sheets are, it is left out of the fit's geometry, and its
/// vertices are weighted with the body's (docs/weights.md). A hat the head only enters, a
/// helmet, a closed piece and the largest piece are not garments.
fn garments(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    t: &Topology,
    pieces: &[Piece],
    sheets: &[bool],
) -> Vec<bool> {
    let mut out = vec![false; pieces.len()];
    if pieces.len() < 2 {
        return out;
    }
    let mut vertices_of: Vec<Vec<DVec3>> = vec![Vec::new(); pieces.len()];
    for (v, &label) in t.component_of_vertex.iter().enumerate() {
        if let Some(list) = vertices_of.get_mut(label as usize) {
            list.push(positions[v]);
        }
    }
    for (g, garment) in pieces.iter().enumerate() {
        if !garment.open || sheets[g] {
            continue;
        }
        let wearers: Vec<(usize, usize)> = (0..pieces.len())
            .filter(|&b| b != g && !sheets[b] && pieces[b].diagonal() > garment.diagonal())
            .filter_map(|b| through_axis(garment, &vertices_of[b]).map(|axis| (b, axis)))
            .collect();
        if wearers.is_empty() {
            continue;
        }
        let own: Vec<[u32; 3]> = triangles
            .iter()
            .copied()
            .filter(|tri| t.component_of_vertex[tri[0] as usize] as usize == g)
            .collect();
        let bvh = TriangleBvh::new(positions, &own);
        let winding = WindingNumber::new(&bvh);
        let inside = |p: DVec3| winding.at(&bvh, p).abs() >= 0.5;
        out[g] = wearers
            .iter()
            .any(|&(b, axis)| worn(garment, axis, &vertices_of[b], &inside));
    }
    out
}

/// The axis along which the points `wearer` (a larger piece's vertices) come out of the box of
/// `garment` on both sides within its cross-section: out of a dress's waist and hem, not only
/// into a hat.
fn through_axis(garment: &Piece, wearer: &[DVec3]) -> Option<usize> {
    (0..3).find(|&axis| {
        let across = |p: &DVec3| {
            (0..3).all(|k| k == axis || (garment.lo[k] <= p[k] && p[k] <= garment.hi[k]))
        };
        let below = wearer
            .iter()
            .any(|p| p[axis] < garment.lo[axis] && across(p));
        let above = wearer
            .iter()
            .any(|p| p[axis] > garment.hi[axis] && across(p));
        below && above
    })
}

/// Whether the points `wearer` within the box of `garment` fill it across `axis` (a body its
/// dress, not a rod a robot's tube: [`WORN_FILL`]) and lie inside it by `inside` (the garment's
/// own winding number), [`WORN_SHARE`] and [`WORN_MIN`] of them, tested on at most
/// [`WORN_SAMPLES`].
fn worn(garment: &Piece, axis: usize, wearer: &[DVec3], inside: &dyn Fn(DVec3) -> bool) -> bool {
    let within: Vec<DVec3> = wearer
        .iter()
        .copied()
        .filter(|p| p.cmpge(garment.lo).all() && p.cmple(garment.hi).all())
        .collect();
    let (lo, hi) = within.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(a, c), &p| (a.min(p), c.max(p)),
    );
    let across = garment.hi - garment.lo;
    let fills = (0..3)
        .filter(|&k| k != axis && across[k] > 0.0)
        .any(|k| hi[k] - lo[k] >= WORN_FILL * across[k]);
    if !fills {
        return false;
    }
    let stride = within.len().div_ceil(WORN_SAMPLES).max(1);
    let tested: Vec<DVec3> = within.into_iter().step_by(stride).collect();
    let count = tested.iter().filter(|&&p| inside(p)).count();
    count >= WORN_MIN && count as f64 >= WORN_SHARE * tested.len() as f64
}

fn measure(positions: &[DVec3], triangles: &[[u32; 3]], t: &Topology) -> Vec<Piece> {
    let mut pieces: Vec<Piece> = (0..t.components)
        .map(|_| Piece {
            lo: DVec3::splat(f64::MAX),
            hi: DVec3::splat(f64::MIN),
            volume: 0.0,
            first: u32::MAX,
            open: false,
        })
        .collect();
    for (v, &label) in t.component_of_vertex.iter().enumerate() {
        if let Some(p) = pieces.get_mut(label as usize) {
            p.lo = p.lo.min(positions[v]);
            p.hi = p.hi.max(positions[v]);
            p.first = p.first.min(v as u32);
        }
    }
    // Volumes relative to each piece's box centre, for precision (as `signed_volume` does).
    for tri in triangles {
        let p = &mut pieces[t.component_of_vertex[tri[0] as usize] as usize];
        let c = (p.lo + p.hi) * 0.5;
        let q = tri.map(|v| positions[v as usize] - c);
        p.volume += q[0].dot(q[1].cross(q[2]));
    }
    for e in &t.boundary_edges {
        pieces[t.component_of_vertex[e[0] as usize] as usize].open = true;
    }
    pieces
}

/// Groups pieces whose (slightly grown) boxes touch; refuses two or more groups of similar
/// size, which is several characters in one file rather than one with accessories.
fn side_by_side(
    pieces: &[Piece],
    diagonal: f64,
    vertex: &dyn Fn(&Piece) -> u32,
) -> Result<(), FitError> {
    let n = pieces.len();
    if n < 2 {
        return Ok(());
    }
    let slack = DVec3::splat(TOUCH_SLACK * diagonal);
    let mut group: Vec<usize> = (0..n).collect();
    fn root(group: &mut [usize], mut i: usize) -> usize {
        while group[i] != i {
            group[i] = group[group[i]];
            i = group[i];
        }
        i
    }
    for a in 0..n {
        for b in a + 1..n {
            let touch = (pieces[a].lo - slack).cmple(pieces[b].hi).all()
                && (pieces[b].lo - slack).cmple(pieces[a].hi).all();
            if touch {
                let (ra, rb) = (root(&mut group, a), root(&mut group, b));
                group[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    // Per group: its box and the first vertex of its first piece.
    let mut boxes: Vec<(usize, DVec3, DVec3, u32)> = Vec::new();
    for (i, piece) in pieces.iter().enumerate().take(n) {
        let r = root(&mut group, i);
        match boxes.iter_mut().find(|g| g.0 == r) {
            Some(g) => {
                g.1 = g.1.min(piece.lo);
                g.2 = g.2.max(piece.hi);
            }
            None => boxes.push((r, piece.lo, piece.hi, vertex(piece))),
        }
    }
    if boxes.len() < 2 {
        return Ok(());
    }
    boxes.sort_by(|a, b| (b.2 - b.1).length().total_cmp(&(a.2 - a.1).length()));
    let size = |g: &(usize, DVec3, DVec3, u32)| (g.2 - g.1).length();
    let similar = boxes
        .iter()
        .filter(|g| size(g) >= SIMILAR_GROUP * size(&boxes[0]))
        .count();
    if similar >= 2 {
        return Err(FitError::SeveralCharacters {
            count: similar,
            first: [boxes[0].3, boxes[1].3],
        });
    }
    Ok(())
}

/// The triangles that bound the union of the pieces: those not inside another piece, judged
/// by the winding number of all of them just outside each triangle. A mesh of one piece keeps
/// them all without the test.
pub fn outer_triangles(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    pieces: usize,
) -> Vec<[u32; 3]> {
    if pieces < 2 {
        return triangles.to_vec();
    }
    let bvh = TriangleBvh::new(positions, triangles);
    let winding = WindingNumber::new(&bvh);
    triangles
        .iter()
        .copied()
        .filter(|tri| {
            let c = tri.map(|v| positions[v as usize]);
            let normal = (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero();
            let centre = (c[0] + c[1] + c[2]) / 3.0;
            winding.at(&bvh, centre + normal * INNER_PROBE) < 0.5
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::topology::analyse;

    /// A tube about the y axis through `(x, z)`: `rings` + 1 rings of 16 vertices from `y0` to
    /// `y1`, outward-wound, capped at the bottom and or the top (a fan to a centre vertex).
    fn tube(
        mesh: &mut (Vec<DVec3>, Vec<[u32; 3]>),
        radius: f64,
        (y0, y1): (f64, f64),
        rings: u32,
        (bottom, top): (bool, bool),
    ) {
        const AROUND: u32 = 16;
        let (positions, triangles) = mesh;
        let first = positions.len() as u32;
        for i in 0..=rings {
            let y = y0 + (y1 - y0) * f64::from(i) / f64::from(rings);
            for j in 0..AROUND {
                let a = std::f64::consts::TAU * f64::from(j) / f64::from(AROUND);
                positions.push(DVec3::new(radius * a.cos(), y, radius * a.sin()));
            }
        }
        let at = |i: u32, j: u32| first + i * AROUND + j % AROUND;
        for i in 0..rings {
            for j in 0..AROUND {
                triangles.push([at(i, j), at(i + 1, j + 1), at(i + 1, j)]);
                triangles.push([at(i, j), at(i, j + 1), at(i + 1, j + 1)]);
            }
        }
        for (cap, ring, y) in [(bottom, 0, y0), (top, rings, y1)] {
            if !cap {
                continue;
            }
            let centre = positions.len() as u32;
            positions.push(DVec3::new(0.0, y, 0.0));
            for j in 0..AROUND {
                let (a, b) = (at(ring, j), at(ring, j + 1));
                triangles.push(if ring == 0 {
                    [centre, b, a]
                } else {
                    [centre, a, b]
                });
            }
        }
    }

    /// The garments `orient_and_check` finds: their count and which pieces are left out.
    fn left_out(mesh: &(Vec<DVec3>, Vec<[u32; 3]>)) -> (usize, Vec<bool>) {
        let (positions, triangles) = mesh;
        let mut triangles = triangles.clone();
        let t = analyse(positions.len(), &triangles);
        let rows: Vec<u32> = (0..positions.len() as u32).collect();
        let (figures, sheets) =
            orient_and_check(positions, &mut triangles, &t, 1.0, &rows).unwrap();
        (figures.garment_pieces, sheets)
    }

    /// A closed body: a capped column 0.2 across and 1 tall, in 20 rings.
    fn body() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut mesh = (Vec::new(), Vec::new());
        tube(&mut mesh, 0.1, (0.0, 1.0), 20, (true, true));
        mesh
    }

    #[test]
    fn an_open_tube_the_body_passes_through_is_a_garment() {
        // A dress: open at both ends, twice the body's width, from 0.2 to 0.8.
        let mut dressed = body();
        tube(&mut dressed, 0.2, (0.2, 0.8), 6, (false, false));
        assert_eq!(left_out(&dressed), (1, vec![false, true]));
    }

    #[test]
    fn a_hat_a_rod_through_a_tube_and_an_empty_tube_are_not_garments() {
        // A hat, closed at its top, that the body only enters from below.
        let mut hat = body();
        tube(&mut hat, 0.2, (0.8, 1.1), 3, (false, true));
        assert_eq!(left_out(&hat), (0, vec![false, false]));
        // A thin rod, longer than the tube, through it: it fills a tenth of it across.
        let mut rod = (Vec::new(), Vec::new());
        tube(&mut rod, 0.2, (0.2, 0.8), 6, (false, false));
        tube(&mut rod, 0.02, (-0.5, 1.5), 40, (true, true));
        assert_eq!(left_out(&rod).0, 0);
        // An open tube beside the body (a bag at its hip, within the touching slack, so one
        // character), nothing through it.
        let mut beside = body();
        let first = beside.0.len();
        tube(&mut beside, 0.2, (0.2, 0.8), 6, (false, false));
        for p in &mut beside.0[first..] {
            p.x += 0.32;
        }
        assert_eq!(left_out(&beside).0, 0);
    }
}
