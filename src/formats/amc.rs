//! AMC (Acclaim motion): frames of per-bone values, read against a parsed ASF.
//! See `docs/formats.md`.
//!
//! Lenient where it is safe (blank lines, CR, comments), strict where data would be lost
//! (an unknown bone, a wrong value count, a non-numeric or non-finite value, frame numbers out
//! of sequence, a bone twice in a frame). Rotations are stored in radians.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::asf::{AngleUnit, Asf, Dof};
use super::error::{FormatError, Warning};
use super::text::{FileKind, MAX_MAGNITUDE, hint_wrong_kind, last_line, number, quote, read_text};

/// The largest frame number accepted: 2^32 - 1 frames is over a year at 120 fps, and keeps
/// frame numbers exact in `f64` and `u32` arithmetic downstream.
pub const MAX_FRAME_NUMBER: u64 = u32::MAX as u64;

#[derive(Debug, Clone, PartialEq)]
pub struct AmcFrame {
    /// As in the file (CMU starts at 1).
    pub number: u64,
    /// Line of the frame number.
    pub line: usize,
    /// In `AsfRoot::order`; rotations in radians.
    pub root: [f64; 6],
    /// Indexed like `Asf::bones`; values in that bone's dof order, rotations in radians. A bone
    /// missing from the frame is all 0 (and warned about).
    pub bones: Vec<Vec<f64>>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Amc {
    pub path: PathBuf,
    /// The unit the file's angles were in (stored values are radians regardless).
    pub angle: AngleUnit,
    pub frames: Vec<AmcFrame>,
    pub warnings: Vec<Warning>,
}

impl Amc {
    pub fn load(path: &Path, asf: &Asf) -> Result<Amc, FormatError> {
        let text = read_text(path)?;
        Amc::parse(&text, path, asf)
    }

    /// Parses AMC text against `asf`; `path` only names the source in messages.
    pub fn parse(text: &str, path: &Path, asf: &Asf) -> Result<Amc, FormatError> {
        parse(text, path, asf).map_err(|error| hint_wrong_kind(error, text, FileKind::Amc))
    }
}

/// Where a line's values go: the root or a bone.
#[derive(Clone, Copy, PartialEq)]
enum Target {
    Root,
    Bone(usize),
}

/// Per-bone bookkeeping for the "missing from N frames" warnings.
struct Missing {
    frames: usize,
    first_frame: u64,
    first_line: usize,
}

fn parse(text: &str, path: &Path, asf: &Asf) -> Result<Amc, FormatError> {
    let mut parser = Parser::new(path, asf);
    for (index, raw) in text.split('\n').enumerate() {
        parser.line(index + 1, raw)?;
    }
    parser.finish(text)
}

/// The reader's state between lines: the header's unit, the frames so far, and the
/// bookkeeping behind the "bone twice in a frame" errors and "missing" warnings.
struct Parser<'a> {
    path: &'a Path,
    asf: &'a Asf,
    names: HashMap<&'a str, Target>,
    /// Set by the header; fixed (defaulting to degrees) at the first frame.
    angle: Option<AngleUnit>,
    /// Rotation-to-radian factors per value, fixed once the header names the unit.
    factors: Vec<Vec<f64>>,
    root_factors: [f64; 6],
    frames: Vec<AmcFrame>,
    /// The bone order of the previous frame: the next line is almost always the same bone
    /// as in the previous frame, which saves a hash lookup per line.
    previous_order: Vec<Target>,
    current_order: Vec<Target>,
    /// Line on which each target was set in the current frame (0 = not yet).
    seen_bone: Vec<usize>,
    seen_root: usize,
    missing: Vec<Option<Missing>>,
    root_missing: Option<Missing>,
    warnings: Vec<Warning>,
}

impl<'a> Parser<'a> {
    fn new(path: &'a Path, asf: &'a Asf) -> Parser<'a> {
        let names = asf
            .bones
            .iter()
            .enumerate()
            .map(|(i, bone)| (bone.name.as_str(), Target::Bone(i)))
            .chain(std::iter::once(("root", Target::Root)))
            .collect();
        Parser {
            path,
            asf,
            names,
            angle: None,
            factors: Vec::new(),
            root_factors: [1.0; 6],
            frames: Vec::new(),
            previous_order: Vec::new(),
            current_order: Vec::new(),
            seen_bone: vec![0; asf.bones.len()],
            seen_root: 0,
            missing: (0..asf.bones.len()).map(|_| None).collect(),
            root_missing: None,
            warnings: Vec::new(),
        }
    }

    fn error(&self, line: usize, message: String) -> FormatError {
        FormatError::at(self.path, line, message)
    }

    /// One line: a header keyword, a frame number alone on its line, or a bone line.
    fn line(&mut self, line_no: usize, raw: &str) -> Result<(), FormatError> {
        // A token starting with `#` begins a comment. Checking tokens rather than searching
        // each line for `#` saves a pass over the bytes (`3#x` is then a bad number, not 3).
        let mut tokens = raw
            .split_ascii_whitespace()
            .take_while(|token| !token.starts_with('#'));
        let Some(first) = tokens.next() else {
            return Ok(());
        };
        if first.starts_with(':') {
            return self.header_keyword(line_no, first);
        }
        let second = tokens.next();
        if first.as_bytes().first().is_some_and(u8::is_ascii_digit) && second.is_none() {
            return self.frame_number(line_no, first);
        }
        self.bone_line(line_no, first, second.into_iter().chain(tokens))
    }

    fn header_keyword(&mut self, line_no: usize, keyword: &str) -> Result<(), FormatError> {
        if !self.frames.is_empty() {
            return Err(self.error(
                line_no,
                format!(
                    "expected a bone line or a frame number, found the header keyword {} after the first frame",
                    quote(keyword)
                ),
            ));
        }
        match keyword.to_ascii_uppercase().as_str() {
            ":FULLY-SPECIFIED" => {}
            ":DEGREES" => self.angle = Some(AngleUnit::Degrees),
            ":RADIANS" => self.angle = Some(AngleUnit::Radians),
            _ => self.warnings.push(Warning::at(
                self.path,
                line_no,
                format!("ignored the unknown header keyword {}", quote(keyword)),
            )),
        }
        Ok(())
    }

    /// Starts a frame: closes the previous one, or ends the header before the first.
    fn frame_number(&mut self, line_no: usize, token: &str) -> Result<(), FormatError> {
        let number: u64 = token
            .parse()
            .ok()
            .filter(|n| *n <= MAX_FRAME_NUMBER)
            .ok_or_else(|| {
                self.error(
                    line_no,
                    format!(
                        "expected a frame number from 0 to {MAX_FRAME_NUMBER}, found {}",
                        quote(token)
                    ),
                )
            })?;
        if let Some(last) = self.frames.last() {
            if number <= last.number {
                return Err(self.error(
                    line_no,
                    format!(
                        "expected a frame number above {} (frame numbers must increase), found {number}",
                        last.number
                    ),
                ));
            }
            self.close_frame();
            std::mem::swap(&mut self.previous_order, &mut self.current_order);
            self.current_order.clear();
        } else {
            self.fix_angle_unit(line_no);
        }
        self.frames.push(AmcFrame {
            number,
            line: line_no,
            root: [0.0; 6],
            bones: self
                .asf
                .bones
                .iter()
                .map(|bone| vec![0.0; bone.dofs.len()])
                .collect(),
        });
        Ok(())
    }

    /// The header is over: fixes the unit and the per-value factors to radians.
    fn fix_angle_unit(&mut self, line_no: usize) {
        let unit = match self.angle {
            Some(unit) => unit,
            None => {
                self.warnings.push(Warning::at(
                    self.path,
                    line_no,
                    "no :DEGREES or :RADIANS before the first frame; assuming degrees",
                ));
                AngleUnit::Degrees
            }
        };
        self.angle = Some(unit);
        let to_radians = unit.to_radians_factor();
        let factor = |dof: &Dof| if dof.is_rotation() { to_radians } else { 1.0 };
        self.factors = self
            .asf
            .bones
            .iter()
            .map(|bone| bone.dofs.iter().map(factor).collect())
            .collect();
        for (slot, dof) in self.root_factors.iter_mut().zip(&self.asf.root.order) {
            *slot = factor(dof);
        }
    }

    /// Counts the bones (with dofs) and the root that the last frame left out, and resets the
    /// per-frame "seen" lines.
    fn close_frame(&mut self) {
        let Some(frame) = self.frames.last() else {
            return;
        };
        let (number, line) = (frame.number, frame.line);
        let note = |slot: &mut Option<Missing>| match slot {
            Some(m) => m.frames += 1,
            None => {
                *slot = Some(Missing {
                    frames: 1,
                    first_frame: number,
                    first_line: line,
                })
            }
        };
        for (i, seen) in self.seen_bone.iter_mut().enumerate() {
            let has_dofs = self.asf.bones.get(i).is_some_and(|b| !b.dofs.is_empty());
            if *seen == 0
                && has_dofs
                && let Some(slot) = self.missing.get_mut(i)
            {
                note(slot);
            }
            *seen = 0;
        }
        if self.seen_root == 0 {
            note(&mut self.root_missing);
        }
        self.seen_root = 0;
    }

    /// `name v1 v2 ...`: the values into the current frame's slot for that bone.
    fn bone_line<'t>(
        &mut self,
        line_no: usize,
        first: &str,
        tokens: impl Iterator<Item = &'t str>,
    ) -> Result<(), FormatError> {
        if self.frames.is_empty() {
            return Err(self.error(
                line_no,
                format!(
                    "expected a frame number before the first bone line, found {}",
                    quote(first)
                ),
            ));
        }
        let target = self.target_of(line_no, first)?;
        self.current_order.push(target);
        let asf = self.asf;
        let path = self.path;
        let error = |message: String| FormatError::at(path, line_no, message);
        let Some(frame) = self.frames.last_mut() else {
            return Err(error(format!("internal: no frame for {}", quote(first))));
        };
        let (values, scale, seen, bone_name): (&mut [f64], &[f64], &mut usize, &str) = match target
        {
            Target::Root => (
                &mut frame.root,
                &self.root_factors,
                &mut self.seen_root,
                "root",
            ),
            Target::Bone(i) => match (
                frame.bones.get_mut(i),
                self.factors.get(i),
                self.seen_bone.get_mut(i),
                asf.bones.get(i),
            ) {
                (Some(values), Some(scale), Some(seen), Some(bone)) => (
                    values.as_mut_slice(),
                    scale.as_slice(),
                    seen,
                    bone.name.as_str(),
                ),
                _ => {
                    return Err(error(format!("internal: no slot for {}", quote(first))));
                }
            },
        };
        if *seen != 0 {
            return Err(error(format!(
                "expected each bone once per frame, found {} again (first on line {} in frame {})",
                quote(bone_name),
                *seen,
                frame.number
            )));
        }
        *seen = line_no;
        let expected = values.len();
        let count = read_values(values, scale, tokens, bone_name, error)?;
        if count != expected {
            let what = if count > expected {
                "more".to_string()
            } else {
                count.to_string()
            };
            return Err(error(format!(
                "expected {expected} values for {} ({}), found {what}",
                quote(bone_name),
                self.dof_description(target)
            )));
        }
        Ok(())
    }

    /// The root or bone a line names; the previous frame's order predicts it.
    fn target_of(&self, line_no: usize, name: &str) -> Result<Target, FormatError> {
        let asf = self.asf;
        let predicted = self
            .previous_order
            .get(self.current_order.len())
            .copied()
            .filter(|target| match target {
                Target::Root => name == "root",
                Target::Bone(i) => asf.bones.get(*i).is_some_and(|b| b.name == name),
            });
        predicted
            .or_else(|| self.names.get(name).copied())
            .ok_or_else(|| self.unknown_bone(line_no, name))
    }

    /// The error for a line whose first token names no bone, with a hint at the likely cause.
    fn unknown_bone(&self, line_no: usize, name: &str) -> FormatError {
        let asf = self.asf;
        let mut e = self.error(
            line_no,
            format!(
                "expected a bone of the skeleton {}, found the unknown bone {}",
                asf.path.display(),
                quote(name)
            ),
        );
        if name.parse::<u64>().is_ok() {
            e.message = format!(
                "expected a frame number alone on its line or a bone name, found {} followed by values",
                quote(name)
            );
        } else if name.parse::<f64>().is_ok() {
            e.message = format!(
                "expected a bone name at the start of the line, found the number {}: the line has lost its bone name",
                quote(name)
            );
        } else if let Some(close) = asf.bones.iter().find(|b| b.name.eq_ignore_ascii_case(name)) {
            e = e.with_hint(format!(
                "bone names are case-sensitive; the skeleton has {}",
                quote(&close.name)
            ));
        } else {
            e = e.with_hint("is this motion for another skeleton (ASF)?");
        }
        e
    }

    /// What a line for `target` should hold, for the value-count error.
    fn dof_description(&self, target: Target) -> String {
        match target {
            Target::Root => "root order".to_string(),
            Target::Bone(i) => {
                let names: Vec<&str> = self
                    .asf
                    .bones
                    .get(i)
                    .map(|b| b.dofs.iter().map(|d| d.name()).collect())
                    .unwrap_or_default();
                if names.is_empty() {
                    "no dof in the ASF".to_string()
                } else {
                    format!("dof {}", names.join(" "))
                }
            }
        }
    }

    /// After the last line: closes the last frame and warns once per bone missing from frames.
    fn finish(mut self, text: &str) -> Result<Amc, FormatError> {
        if self.frames.is_empty() {
            return Err(self.error(
                last_line(text),
                "expected at least one frame (a line holding a frame number), found none"
                    .to_string(),
            ));
        }
        self.close_frame();
        let frame_count = self.frames.len();
        let path = self.path;
        let mut note_missing = |name: &str, m: &Missing| {
            self.warnings.push(Warning::at(
                path,
                m.first_line,
                format!(
                    "bone {} is missing from {} of {} frames (the first is frame {}); its values are 0 there",
                    quote(name),
                    m.frames,
                    frame_count,
                    m.first_frame
                ),
            ))
        };
        if let Some(m) = &self.root_missing {
            note_missing("root", m);
        }
        for (bone, m) in self.asf.bones.iter().zip(&self.missing) {
            if let Some(m) = m {
                note_missing(&bone.name, m);
            }
        }
        Ok(Amc {
            path: path.to_path_buf(),
            angle: self.angle.unwrap_or(AngleUnit::Degrees),
            frames: self.frames,
            warnings: self.warnings,
        })
    }
}

/// Reads a line's values into `values`, scaled to radians by `scale`; returns how many the
/// line holds (one past `values.len()` as soon as there are more).
fn read_values<'t>(
    values: &mut [f64],
    scale: &[f64],
    tokens: impl Iterator<Item = &'t str>,
    bone_name: &str,
    error: impl Fn(String) -> FormatError,
) -> Result<usize, FormatError> {
    let expected = values.len();
    let mut count = 0;
    for token in tokens {
        if count == expected {
            return Ok(count + 1);
        }
        let value: f64 = match token.parse::<f64>() {
            Ok(v) if v.abs() <= MAX_MAGNITUDE => v,
            // docs/formats.md, "Plausibility": a root translation of 1e30 renders blank frames.
            Ok(v) if v.is_finite() => {
                return Err(error(format!(
                    "expected value {} of {} of magnitude at most 1e6 (what f32 rendering can represent), found {}",
                    count + 1,
                    quote(bone_name),
                    quote(token)
                )));
            }
            Ok(_) => {
                return Err(error(format!(
                    "expected a finite number as value {} of {}, found {}",
                    count + 1,
                    quote(bone_name),
                    quote(token)
                )));
            }
            Err(_) => {
                return Err(error(format!(
                    "expected a number as value {} of {}, found {}",
                    count + 1,
                    quote(bone_name),
                    quote(token)
                )));
            }
        };
        values[count] = value * scale[count];
        count += 1;
    }
    Ok(count)
}

/// Writes `:FULLY-SPECIFIED :DEGREES` AMC text that [`Amc::parse`] reads back to the same values
/// (up to the degree/radian conversion). Bones without dof are left out, as CMU does.
pub fn write_amc(amc: &Amc, asf: &Asf) -> String {
    let to_degrees = 180.0 / std::f64::consts::PI;
    let mut out = String::with_capacity(amc.frames.len() * 1024);
    let _ = writeln!(out, "# written by marionette for {}", asf.path.display());
    let _ = writeln!(out, ":FULLY-SPECIFIED");
    let _ = writeln!(out, ":DEGREES");
    let write_values = |out: &mut String, values: &[f64], dofs: &[Dof]| {
        for (value, dof) in values.iter().zip(dofs) {
            let value = if dof.is_rotation() {
                value * to_degrees
            } else {
                *value
            };
            out.push(' ');
            out.push_str(&number(value));
        }
        out.push('\n');
    };
    for frame in &amc.frames {
        let _ = writeln!(out, "{}", frame.number);
        out.push_str("root");
        write_values(&mut out, &frame.root, &asf.root.order);
        for (bone, values) in asf.bones.iter().zip(&frame.bones) {
            if bone.dofs.is_empty() {
                continue;
            }
            out.push_str(&bone.name);
            write_values(&mut out, values, &bone.dofs);
        }
    }
    out
}
