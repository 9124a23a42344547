//! OBJ meshes, loaded through tobj. See `docs/formats.md`.
//!
//! tobj parses and triangulates, and builds the GPU vertices (one per distinct corner). It
//! does not say which `v` line a vertex came from, and its errors carry no line number, so a
//! scan of the text runs first: it checks every line tobj will read (finite coordinates,
//! indices that name an earlier `v`/`vt`/`vn` line) and records the position index of every
//! triangle corner, triangulated the way tobj does (a fan from the first corner). tobj's
//! index stream is then matched corner for corner against the scan, which gives each GPU
//! vertex its original position index (the weights are looked up by it), and the matched
//! positions are checked against each other.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::error::{FormatError, Warning};
use super::text::{FileKind, last_line, number, numbered_lines, parse_magnitude, quote};

/// One GPU vertex: a distinct (position, normal) pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjVertex {
    /// Index into [`ObjMesh::positions`] (0-based `v` line).
    pub position_index: u32,
    /// Unit length: the file's normal, or the smooth area-weighted normal when the file has
    /// none.
    pub normal: DVec3,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ObjMesh {
    pub path: PathBuf,
    /// Every `v` line, in file order.
    pub positions: Vec<DVec3>,
    /// GPU vertices (distinct position/normal pairs).
    pub vertices: Vec<ObjVertex>,
    /// Triangles into `vertices`, counter-clockwise as in the file.
    pub indices: Vec<u32>,
    /// The same triangles as position indices.
    pub triangles: Vec<[u32; 3]>,
    /// Position indices used by some face, ascending: Pinocchio's renumbering of the vertices.
    pub referenced: Vec<u32>,
    pub warnings: Vec<Warning>,
}

text_format! {
    /// Parses OBJ text. `path` names the source in messages and is where `mtllib` files are looked
    /// for (only to warn when one is missing: materials are not used).
    ObjMesh, FileKind::Obj, load
}

impl ObjMesh {}

/// `v` lines then `f` lines (1-based), as Pinocchio reads them.
pub fn write_obj(positions: &[DVec3], triangles: &[[u32; 3]]) -> String {
    let mut out = String::with_capacity(positions.len() * 32 + triangles.len() * 20);
    for p in positions {
        let _ = writeln!(out, "v {} {} {}", number(p.x), number(p.y), number(p.z));
    }
    for [a, b, c] in triangles {
        let _ = writeln!(
            out,
            "f {} {} {}",
            u64::from(*a) + 1,
            u64::from(*b) + 1,
            u64::from(*c) + 1
        );
    }
    out
}

/// What the scan learns from the text.
struct Scan {
    positions: Vec<DVec3>,
    /// Position index of each triangle corner, in tobj's triangulation order.
    corners: Vec<u32>,
    /// Whether every triangle corner names a normal (`v//vn` or `v/vt/vn`).
    all_corners_have_normals: bool,
    any_corner_has_normal: bool,
    warnings: Vec<Warning>,
}

fn scan(text: &str, path: &Path) -> Result<Scan, FormatError> {
    let mut scanner = Scanner::new(path);
    for (line, raw) in numbered_lines(text) {
        scanner.line(line, raw)?;
    }
    scanner.finish(text)
}

/// The scan's state between lines.
struct Scanner<'a> {
    path: &'a Path,
    positions: Vec<DVec3>,
    texcoords: usize,
    normals: usize,
    /// Whether `v` lines carry colours: tobj needs all or none.
    colored: Option<(bool, usize)>,
    corners: Vec<u32>,
    /// The current face's position indices, reused from face to face.
    face: Vec<u32>,
    all_normals: bool,
    any_normal: bool,
    /// The first face of fewer than 3 vertices, and how many there are.
    short_faces: Option<(usize, usize)>,
    warnings: Vec<Warning>,
}

impl<'a> Scanner<'a> {
    fn new(path: &'a Path) -> Scanner<'a> {
        Scanner {
            path,
            positions: Vec::new(),
            texcoords: 0,
            normals: 0,
            colored: None,
            corners: Vec::new(),
            face: Vec::new(),
            all_normals: true,
            any_normal: false,
            short_faces: None,
            warnings: Vec::new(),
        }
    }

    fn error(&self, line: usize, message: String) -> FormatError {
        FormatError::at(self.path, line, message)
    }

    fn number(&self, token: &str, line: usize, what: &str) -> Result<f64, FormatError> {
        match token.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.error(
                line,
                format!("expected {what} (a finite number), found {}", quote(token)),
            )),
        }
    }

    /// One line, dispatched on its keyword; the ones tobj ignores are skipped.
    fn line(&mut self, line: usize, raw: &str) -> Result<(), FormatError> {
        // Tokenised exactly as tobj does, so that both read the same values.
        let mut words = raw.split_whitespace();
        let Some(keyword) = words.next() else {
            return Ok(());
        };
        let rest: Vec<&str> = words.collect();
        match keyword {
            "v" => self.vertex(line, &rest),
            "vt" => self.texcoord(line, &rest),
            "vn" => self.normal(line, &rest),
            "f" | "l" => self.element(line, keyword, &rest),
            // tobj takes the name after the first space and rejects an empty one.
            "usemtl" if raw.split_once(' ').unwrap_or_default().1.trim().is_empty() => Err(self
                .error(
                    line,
                    "expected a material name after `usemtl`, found none".to_string(),
                )),
            "mtllib" => {
                self.material_library(line, raw);
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// `v x y z`, `v x y z w` or `v x y z r g b`.
    fn vertex(&mut self, line: usize, rest: &[&str]) -> Result<(), FormatError> {
        let kind = match rest.len() {
            3 | 4 => false,
            6 => true,
            n => {
                return Err(self.error(
                    line,
                    format!("expected `v x y z` (optionally `w`, or `r g b`), found {n} values"),
                ));
            }
        };
        let mut p = DVec3::ZERO;
        for (i, token) in rest.iter().take(3).enumerate() {
            // docs/formats.md, "Plausibility": also keeps every coordinate within f32, which
            // tobj reads, so the two readers agree.
            p[i] = parse_magnitude(token, self.path, line, "a vertex coordinate")?;
        }
        if let Some(w) = rest.get(3).filter(|_| rest.len() == 4) {
            let w = self.number(w, line, "the vertex weight w")?;
            if w == 0.0 {
                return Err(self.error(line, "expected a non-zero w, found 0".to_string()));
            }
            p /= w;
            if !p.is_finite() {
                return Err(self.error(
                    line,
                    "expected finite coordinates after dividing by w, found an overflow"
                        .to_string(),
                ));
            }
        }
        if kind {
            for token in &rest[3..] {
                self.number(token, line, "a colour component")?;
            }
        }
        match self.colored {
            None => self.colored = Some((kind, line)),
            Some((first, first_line)) if first != kind => {
                return Err(self.error(
                    line,
                    format!(
                        "expected every `v` line to have colours or none, found {} here but {} on line {first_line}",
                        if kind { "colours" } else { "none" },
                        if first { "colours" } else { "none" },
                    ),
                ));
            }
            Some(_) => {}
        }
        self.positions.push(p);
        Ok(())
    }

    /// `vt u v ...`: two finite numbers at least.
    fn texcoord(&mut self, line: usize, rest: &[&str]) -> Result<(), FormatError> {
        self.leading_numbers(line, rest, 2, "vt u v", "a texture coordinate")?;
        self.texcoords += 1;
        Ok(())
    }

    /// `vn x y z ...`: three finite numbers at least.
    fn normal(&mut self, line: usize, rest: &[&str]) -> Result<(), FormatError> {
        self.leading_numbers(line, rest, 3, "vn x y z", "a normal component")?;
        self.normals += 1;
        Ok(())
    }

    /// Checks that `rest` starts with `count` finite numbers, as tobj will read them.
    fn leading_numbers(
        &self,
        line: usize,
        rest: &[&str],
        count: usize,
        form: &str,
        what: &str,
    ) -> Result<(), FormatError> {
        if rest.len() < count {
            return Err(self.error(
                line,
                format!("expected `{form}`, found {} values", rest.len()),
            ));
        }
        for token in rest.iter().take(count) {
            self.number(token, line, what)?;
        }
        Ok(())
    }

    /// An `f` (face) or `l` (line) element: every corner checked, faces triangulated.
    fn element(&mut self, line: usize, keyword: &str, rest: &[&str]) -> Result<(), FormatError> {
        self.face.clear();
        let mut has_normal = Vec::with_capacity(rest.len());
        for token in rest {
            let (v, vn) = corner(
                token,
                line,
                self.path,
                self.positions.len(),
                self.texcoords,
                self.normals,
            )?;
            self.face.push(v);
            has_normal.push(vn);
        }
        if self.face.is_empty() {
            // tobj fails on it ("invalid polygon"), without saying where.
            return Err(self.error(
                line,
                format!("expected vertex indices after `{keyword}`, found none"),
            ));
        }
        if keyword == "l" {
            if self.face.len() > 2 {
                return Err(self.error(
                    line,
                    format!(
                        "expected a line element of 2 vertices (polylines are not supported), found {}",
                        self.face.len()
                    ),
                ));
            }
            return Ok(());
        }
        if self.face.len() < 3 {
            match &mut self.short_faces {
                Some((_, count)) => *count += 1,
                None => self.short_faces = Some((line, 1)),
            }
            return Ok(());
        }
        // tobj's triangulation: a fan from the first corner.
        let face = &self.face;
        for i in 1..face.len() - 1 {
            self.corners.extend([face[0], face[i], face[i + 1]]);
            for has in [has_normal[0], has_normal[i], has_normal[i + 1]] {
                self.all_normals &= has;
                self.any_normal |= has;
            }
        }
        Ok(())
    }

    /// `mtllib NAME`: materials are not used, but a missing library is worth a warning.
    fn material_library(&mut self, line: usize, raw: &str) {
        let name = raw.split_once(' ').unwrap_or_default().1.trim();
        let file = self.path.parent().unwrap_or(Path::new("")).join(name);
        if name.is_empty() || !file.is_file() {
            self.warnings.push(Warning::at(
                self.path,
                line,
                format!(
                    "material library {} not found; materials are not used",
                    quote(name)
                ),
            ));
        }
    }

    /// After the last line: the short-face warning, and at least one triangle required.
    fn finish(mut self, text: &str) -> Result<Scan, FormatError> {
        if let Some((line, count)) = self.short_faces {
            self.warnings.push(Warning::at(
                self.path,
                line,
                format!("ignored {count} faces of fewer than 3 vertices (the first is here)"),
            ));
        }
        if self.corners.is_empty() {
            return Err(self.error(
                last_line(text),
                "expected faces (`f` lines of 3 or more vertices), found none".to_string(),
            ));
        }
        Ok(Scan {
            positions: self.positions,
            corners: self.corners,
            all_corners_have_normals: self.all_normals,
            any_corner_has_normal: self.any_normal,
            warnings: self.warnings,
        })
    }
}

/// One face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`: returns the 0-based position index and
/// whether it names a normal. Indices must name earlier lines;
/// negative ones count back from the last.
fn corner(
    token: &str,
    line: usize,
    path: &Path,
    positions: usize,
    texcoords: usize,
    normals: usize,
) -> Result<(u32, bool), FormatError> {
    let mut parts = token.split('/');
    let resolve =
        |part: Option<&str>, count: usize, what: &str| -> Result<Option<usize>, FormatError> {
            let part = match part {
                None | Some("") => return Ok(None),
                Some(part) => part,
            };
            let within = || {
                if part == token {
                    quote(part)
                } else {
                    format!("{} in {}", quote(part), quote(token))
                }
            };
            let range =
                || format!("from 1 to {count} or -1 to -{count} (the `{what}` lines before it)");
            let index: i64 = part.parse().map_err(|_| {
                FormatError::at(
                    path,
                    line,
                    format!("expected a `{what}` index (an integer), found {}", within()),
                )
            })?;
            let resolved = if index > 0 {
                usize::try_from(index - 1).ok().filter(|&i| i < count)
            } else if index < 0 {
                usize::try_from(index.unsigned_abs())
                    .ok()
                    .and_then(|back| count.checked_sub(back))
            } else {
                None
            };
            resolved.map(Some).ok_or_else(|| {
                FormatError::at(
                    path,
                    line,
                    if count == 0 {
                        format!(
                            "found a `{what}` index, {}, but no `{what}` line comes before it",
                            within()
                        )
                    } else {
                        format!("expected a `{what}` index {}, found {}", range(), within())
                    },
                )
            })
        };
    let v = resolve(parts.next(), positions, "v")?;
    resolve(parts.next(), texcoords, "vt")?;
    let vn = resolve(parts.next(), normals, "vn")?;
    if parts.next().is_some() {
        return Err(FormatError::at(
            path,
            line,
            format!(
                "expected a face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`, found {}",
                quote(token)
            ),
        ));
    }
    let v = v.ok_or_else(|| {
        FormatError::at(
            path,
            line,
            format!(
                "expected a vertex index in the face corner, found {}",
                quote(token)
            ),
        )
    })?;
    let v = u32::try_from(v).map_err(|_| {
        FormatError::at(path, line, "expected fewer than 2^32 vertices".to_string())
    })?;
    Ok((v, vn.is_some()))
}

/// Smooth normals at each position: the sum of the adjacent triangles' normals weighted by
/// their area (the unnormalised cross product is twice the area), normalised. Positions no
/// triangle of non-zero area touches get `None`.
fn area_weighted_normals(positions: &[DVec3], corners: &[u32]) -> Vec<Option<DVec3>> {
    let mut sums = vec![DVec3::ZERO; positions.len()];
    for tri in corners.chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| i as usize);
        let (Some(pa), Some(pb), Some(pc)) = (positions.get(a), positions.get(b), positions.get(c))
        else {
            continue;
        };
        let n = (*pb - *pa).cross(*pc - *pa);
        if !n.is_finite() {
            continue;
        }
        for i in [a, b, c] {
            sums[i] += n;
        }
    }
    sums.into_iter().map(|n| n.try_normalize()).collect()
}

/// Loads the mesh in the phases the module comment describes: the index scan, tobj's parse,
/// the normals, the corner-for-corner match that welds the GPU vertices, and the positions
/// some face uses.
fn load(text: &str, path: &Path) -> Result<ObjMesh, FormatError> {
    let Scan {
        positions,
        corners,
        all_corners_have_normals,
        any_corner_has_normal,
        mut warnings,
    } = scan(text, path)?;
    let models = tobj_models(text, path)?;

    if any_corner_has_normal && !all_corners_have_normals {
        warnings.push(Warning::whole_file(
            path,
            "some faces have normals and some do not; computed smooth normals for the whole mesh",
        ));
    }
    // `None`: every corner has the file's normal, which wins.
    let smooth = (!all_corners_have_normals).then(|| area_weighted_normals(&positions, &corners));

    let welded = weld(&models, &positions, &corners, smooth.as_deref(), path)?;
    let flat_normals = welded.flat_normals;
    if flat_normals > 0 {
        warnings.push(Warning::whole_file(
            path,
            format!(
                "{flat_normals} vertices have no defined normal (a zero normal, or only degenerate triangles); set to +Y"
            ),
        ));
    }

    let triangles: Vec<[u32; 3]> = corners
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    let referenced = referenced_positions(positions.len(), &corners);
    let unused = positions.len() - referenced.len();
    if unused > 0 {
        warnings.push(Warning::whole_file(
            path,
            format!(
                "{unused} of {} `v` lines are used by no face (Pinocchio drops them and renumbers the rest)",
                positions.len()
            ),
        ));
    }
    Ok(ObjMesh {
        path: path.to_path_buf(),
        positions,
        vertices: welded.vertices,
        indices: welded.indices,
        triangles,
        referenced,
        warnings,
    })
}

/// A disagreement between tobj and the index scan: a bug in one of them, not in the file.
fn internal(path: &Path, what: impl std::fmt::Display) -> FormatError {
    FormatError::whole_file(
        path,
        format!("internal: tobj and the index scan disagree ({what})"),
    )
    .with_hint("please report this file")
}

/// tobj's triangulated, single-index models of the text.
fn tobj_models(text: &str, path: &Path) -> Result<Vec<tobj::Model>, FormatError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // Materials are never used: the loader reports every library as absent (the scan warned).
    let (models, _materials) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| internal(path, format!("tobj: {e}")))?;
    Ok(models)
}

/// The GPU vertices (one per distinct position and normal) and the triangles into them.
struct Welded {
    vertices: Vec<ObjVertex>,
    indices: Vec<u32>,
    /// Vertices that had no defined normal and were given +Y.
    flat_normals: usize,
    /// (position index, normal bits) → vertex.
    distinct: HashMap<(u32, [u64; 3]), u32>,
}

impl Welded {
    /// The vertex of `position` with `normal`, made on first sight.
    fn vertex(&mut self, position: u32, normal: Option<DVec3>) -> u32 {
        let normal = normal.unwrap_or_else(|| {
            self.flat_normals += 1;
            DVec3::Y
        });
        let key = (position, normal.to_array().map(f64::to_bits));
        let next = self.vertices.len() as u32;
        let vertices = &mut self.vertices;
        *self.distinct.entry(key).or_insert_with(|| {
            vertices.push(ObjVertex {
                position_index: position,
                normal,
            });
            next
        })
    }
}

/// Walks tobj's index stream beside the scan's corners, which gives each of tobj's vertices
/// its original position index (checked against tobj's position), and welds the GPU vertices.
/// `smooth` holds the computed normals, or is `None` where the file's normals are used.
fn weld(
    models: &[tobj::Model],
    positions: &[DVec3],
    corners: &[u32],
    smooth: Option<&[Option<DVec3>]>,
    path: &Path,
) -> Result<Welded, FormatError> {
    let mut welded = Welded {
        vertices: Vec::new(),
        indices: Vec::with_capacity(corners.len()),
        flat_normals: 0,
        distinct: HashMap::new(),
    };
    let mut stream = corners.iter();
    for model in models {
        let mesh = &model.mesh;
        let locals = mesh.positions.len() / 3;
        // Original position index and GPU vertex of each of tobj's vertices in this model.
        let mut origin: Vec<Option<u32>> = vec![None; locals];
        let mut gpu: Vec<Option<u32>> = vec![None; locals];
        for &local in &mesh.indices {
            let local = local as usize;
            let &position = stream
                .next()
                .ok_or_else(|| internal(path, "tobj has more corners"))?;
            let slot = origin
                .get_mut(local)
                .ok_or_else(|| internal(path, "index past tobj's vertices"))?;
            match *slot {
                Some(known) if known != position => {
                    return Err(internal(
                        path,
                        format!("vertex {local} is both position {known} and {position}"),
                    ));
                }
                Some(_) => {}
                None => {
                    *slot = Some(position);
                    check_position(mesh, local, positions, position, path)?;
                    let normal = match smooth {
                        None => mesh
                            .normals
                            .get(3 * local..3 * local + 3)
                            .map(|n| DVec3::new(n[0].into(), n[1].into(), n[2].into()))
                            .and_then(DVec3::try_normalize),
                        Some(smooth) => smooth.get(position as usize).copied().flatten(),
                    };
                    gpu[local] = Some(welded.vertex(position, normal));
                }
            }
            let id = gpu[local].ok_or_else(|| internal(path, "vertex without an id"))?;
            welded.indices.push(id);
        }
    }
    if stream.next().is_some() {
        return Err(internal(path, "tobj has fewer corners"));
    }
    Ok(welded)
}

/// Checks that tobj's vertex `local` sits where the scan's `position` does.
fn check_position(
    mesh: &tobj::Mesh,
    local: usize,
    positions: &[DVec3],
    position: u32,
    path: &Path,
) -> Result<(), FormatError> {
    let ours = positions
        .get(position as usize)
        .copied()
        .ok_or_else(|| internal(path, "position index past the `v` lines"))?;
    let theirs = DVec3::new(
        f64::from(mesh.positions[3 * local]),
        f64::from(mesh.positions[3 * local + 1]),
        f64::from(mesh.positions[3 * local + 2]),
    );
    // tobj reads f32: agree to f32 precision.
    if (ours - theirs).abs().max_element() > 1e-6 * ours.abs().max_element().max(1.0) {
        return Err(internal(
            path,
            format!("position {position} is {ours} here and {theirs} in tobj"),
        ));
    }
    Ok(())
}

/// Position indices some corner uses, ascending.
fn referenced_positions(count: usize, corners: &[u32]) -> Vec<u32> {
    let mut used = vec![false; count];
    for &c in corners {
        if let Some(u) = used.get_mut(c as usize) {
            *u = true;
        }
    }
    (0..count as u32).filter(|&i| used[i as usize]).collect()
}
