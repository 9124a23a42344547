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
use super::text::{FileKind, hint_wrong_kind, last_line, number, quote, read_text};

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
    let error = |line: usize, message: String| FormatError::at(path, line, message);
    let mut warnings = Vec::new();
    let names: HashMap<&str, Target> = asf
        .bones
        .iter()
        .enumerate()
        .map(|(i, bone)| (bone.name.as_str(), Target::Bone(i)))
        .chain(std::iter::once(("root", Target::Root)))
        .collect();
    // Rotation-to-radian factors per value, fixed once the header names the unit.
    let mut angle: Option<AngleUnit> = None;
    let mut factors: Vec<Vec<f64>> = Vec::new();
    let mut root_factors = [1.0; 6];

    let mut frames: Vec<AmcFrame> = Vec::new();
    // The bone order of the previous frame: the next line is almost always the same bone
    // as in the previous frame, which saves a hash lookup per line.
    let mut previous_order: Vec<Target> = Vec::new();
    let mut current_order: Vec<Target> = Vec::new();
    // Line on which each target was set in the current frame (0 = not yet).
    let mut seen_bone: Vec<usize> = vec![0; asf.bones.len()];
    let mut seen_root = 0usize;
    let mut missing: Vec<Option<Missing>> = (0..asf.bones.len()).map(|_| None).collect();
    let mut root_missing: Option<Missing> = None;

    let close_frame = |frame: &AmcFrame,
                       seen_bone: &mut [usize],
                       seen_root: &mut usize,
                       missing: &mut [Option<Missing>],
                       root_missing: &mut Option<Missing>| {
        let note = |slot: &mut Option<Missing>| match slot {
            Some(m) => m.frames += 1,
            None => {
                *slot = Some(Missing {
                    frames: 1,
                    first_frame: frame.number,
                    first_line: frame.line,
                })
            }
        };
        for (i, seen) in seen_bone.iter_mut().enumerate() {
            let has_dofs = asf.bones.get(i).is_some_and(|b| !b.dofs.is_empty());
            if *seen == 0 && has_dofs {
                if let Some(slot) = missing.get_mut(i) {
                    note(slot);
                }
            }
            *seen = 0;
        }
        if *seen_root == 0 {
            note(root_missing);
        }
        *seen_root = 0;
    };

    let mut line_no = 0usize;
    for raw in text.split('\n') {
        line_no += 1;
        // A token starting with `#` begins a comment. Checking tokens rather than searching
        // each line for `#` saves a pass over the bytes (`3#x` is then a bad number, not 3).
        let mut tokens = raw
            .split_ascii_whitespace()
            .take_while(|token| !token.starts_with('#'));
        let Some(first) = tokens.next() else {
            continue;
        };
        let is_keyword = first.starts_with(':');
        let is_digit = first.as_bytes().first().is_some_and(u8::is_ascii_digit);

        if is_keyword {
            if !frames.is_empty() {
                return Err(error(
                    line_no,
                    format!(
                        "expected a bone line or a frame number, found the header keyword {} after the first frame",
                        quote(first)
                    ),
                ));
            }
            match first.to_ascii_uppercase().as_str() {
                ":FULLY-SPECIFIED" => {}
                ":DEGREES" => angle = Some(AngleUnit::Degrees),
                ":RADIANS" => angle = Some(AngleUnit::Radians),
                _ => warnings.push(Warning::at(
                    path,
                    line_no,
                    format!("ignored the unknown header keyword {}", quote(first)),
                )),
            }
            continue;
        }

        let second = tokens.next();
        if is_digit && second.is_none() {
            // A frame number, alone on its line.
            let number: u64 = first
                .parse()
                .ok()
                .filter(|n| *n <= MAX_FRAME_NUMBER)
                .ok_or_else(|| {
                    error(
                        line_no,
                        format!(
                            "expected a frame number from 0 to {MAX_FRAME_NUMBER}, found {}",
                            quote(first)
                        ),
                    )
                })?;
            if let Some(last) = frames.last() {
                if number <= last.number {
                    return Err(error(
                        line_no,
                        format!(
                            "expected a frame number above {} (frame numbers must increase), found {number}",
                            last.number
                        ),
                    ));
                }
                close_frame(
                    last,
                    &mut seen_bone,
                    &mut seen_root,
                    &mut missing,
                    &mut root_missing,
                );
                std::mem::swap(&mut previous_order, &mut current_order);
                current_order.clear();
            } else {
                // The header is over: fix the unit.
                let unit = match angle {
                    Some(unit) => unit,
                    None => {
                        warnings.push(Warning::at(
                            path,
                            line_no,
                            "no :DEGREES or :RADIANS before the first frame; assuming degrees",
                        ));
                        AngleUnit::Degrees
                    }
                };
                angle = Some(unit);
                let to_radians = unit.to_radians_factor();
                let factor = |dof: &Dof| if dof.is_rotation() { to_radians } else { 1.0 };
                factors = asf
                    .bones
                    .iter()
                    .map(|bone| bone.dofs.iter().map(factor).collect())
                    .collect();
                for (slot, dof) in root_factors.iter_mut().zip(&asf.root.order) {
                    *slot = factor(dof);
                }
            }
            frames.push(AmcFrame {
                number,
                line: line_no,
                root: [0.0; 6],
                bones: asf
                    .bones
                    .iter()
                    .map(|bone| vec![0.0; bone.dofs.len()])
                    .collect(),
            });
            continue;
        }

        // A bone line.
        let Some(frame) = frames.last_mut() else {
            return Err(error(
                line_no,
                format!(
                    "expected a frame number before the first bone line, found {}",
                    quote(first)
                ),
            ));
        };
        let position = current_order.len();
        let predicted = previous_order
            .get(position)
            .copied()
            .filter(|target| match target {
                Target::Root => first == "root",
                Target::Bone(i) => asf.bones.get(*i).is_some_and(|b| b.name == first),
            });
        let target = match predicted.or_else(|| names.get(first).copied()) {
            Some(target) => target,
            None => {
                let mut e = error(
                    line_no,
                    format!(
                        "expected a bone of the skeleton {}, found the unknown bone {}",
                        asf.path.display(),
                        quote(first)
                    ),
                );
                if first.parse::<u64>().is_ok() {
                    e.message = format!(
                        "expected a frame number alone on its line or a bone name, found {} followed by values",
                        quote(first)
                    );
                } else if let Some(close) = asf
                    .bones
                    .iter()
                    .find(|b| b.name.eq_ignore_ascii_case(first))
                {
                    e = e.with_hint(format!(
                        "bone names are case-sensitive; the skeleton has {}",
                        quote(&close.name)
                    ));
                } else {
                    e = e.with_hint("is this motion for another skeleton (ASF)?");
                }
                return Err(e);
            }
        };
        current_order.push(target);
        let tokens = second.into_iter().chain(tokens);
        let (values, scale, seen, bone_name): (&mut [f64], &[f64], &mut usize, &str) = match target
        {
            Target::Root => (&mut frame.root, &root_factors, &mut seen_root, "root"),
            Target::Bone(i) => match (
                frame.bones.get_mut(i),
                factors.get(i),
                seen_bone.get_mut(i),
                asf.bones.get(i),
            ) {
                (Some(values), Some(scale), Some(seen), Some(bone)) => (
                    values.as_mut_slice(),
                    scale.as_slice(),
                    seen,
                    bone.name.as_str(),
                ),
                _ => {
                    return Err(error(
                        line_no,
                        format!("internal: no slot for {}", quote(first)),
                    ));
                }
            },
        };
        if *seen != 0 {
            return Err(error(
                line_no,
                format!(
                    "expected each bone once per frame, found {} again (first on line {} in frame {})",
                    quote(bone_name),
                    *seen,
                    frame.number
                ),
            ));
        }
        *seen = line_no;
        let expected = values.len();
        let mut count = 0;
        for token in tokens {
            if count == expected {
                count += 1;
                break;
            }
            let value: f64 = match token.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                Ok(_) => {
                    return Err(error(
                        line_no,
                        format!(
                            "expected a finite number as value {} of {}, found {}",
                            count + 1,
                            quote(bone_name),
                            quote(token)
                        ),
                    ));
                }
                Err(_) => {
                    return Err(error(
                        line_no,
                        format!(
                            "expected a number as value {} of {}, found {}",
                            count + 1,
                            quote(bone_name),
                            quote(token)
                        ),
                    ));
                }
            };
            values[count] = value * scale[count];
            count += 1;
        }
        if count != expected {
            let what = if count > expected {
                "more".to_string()
            } else {
                count.to_string()
            };
            let dofs = match target {
                Target::Root => "root order".to_string(),
                Target::Bone(i) => {
                    let names: Vec<&str> = asf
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
            };
            return Err(error(
                line_no,
                format!(
                    "expected {expected} values for {} ({dofs}), found {what}",
                    quote(bone_name)
                ),
            ));
        }
    }

    let Some(last) = frames.last() else {
        return Err(error(
            last_line(text),
            "expected at least one frame (a line holding a frame number), found none".to_string(),
        ));
    };
    close_frame(
        last,
        &mut seen_bone,
        &mut seen_root,
        &mut missing,
        &mut root_missing,
    );
    let mut note_missing = |name: &str, m: &Missing| {
        warnings.push(Warning::at(
            path,
            m.first_line,
            format!(
                "bone {} is missing from {} of {} frames (the first is frame {}); its values are 0 there",
                quote(name),
                m.frames,
                frames.len(),
                m.first_frame
            ),
        ))
    };
    if let Some(m) = &root_missing {
        note_missing("root", m);
    }
    for (bone, m) in asf.bones.iter().zip(&missing) {
        if let Some(m) = m {
            note_missing(&bone.name, m);
        }
    }
    Ok(Amc {
        path: path.to_path_buf(),
        angle: angle.unwrap_or(AngleUnit::Degrees),
        frames,
        warnings,
    })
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
