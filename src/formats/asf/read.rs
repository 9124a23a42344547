//! The ASF reader: a line-by-line parser by section and keyword (`docs/formats.md`).

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;

use crate::formats::error::{FormatError, Warning};
use crate::formats::text::{
    asf_tokens, last_line, numbered_lines, parse_extended, parse_integer, parse_magnitude, quote,
    strip_comment,
};

use super::{AngleUnit, Asf, AsfBone, AsfRoot, Axis, Dof, Units};

/// How much a direction's length may differ from 1 before the reader warns that it
/// normalised it. CMU's six-digit directions are within 1e-6 of unit length.
const DIRECTION_TOLERANCE: f64 = 1e-3;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Section {
    Start,
    Version,
    Name,
    Units,
    Documentation,
    Root,
    Bonedata,
    Hierarchy,
    Unknown,
}

/// A bone between `begin` and `end`; each field remembers the line it came from.
#[derive(Default)]
struct BoneDraft {
    line: usize,
    id: Option<(i64, usize)>,
    name: Option<(String, usize)>,
    direction: Option<(DVec3, usize)>,
    length: Option<(f64, usize)>,
    axis: Option<(DVec3, [Axis; 3], usize)>,
    dofs: Option<(Vec<Dof>, usize)>,
    /// Limit numbers as read (pairs), and the `limits` line.
    limits: Option<(Vec<f64>, usize)>,
    /// The last keyword was `limits`: lines that start with a number continue it.
    in_limits: bool,
}

/// How the errors of a list of distinct dofs name what they expected: `one` for a token that is
/// not one ("a dof (rx ry rz tx ty tz l)"), `each` for one given twice ("dof").
struct DofWords {
    one: &'static str,
    each: &'static str,
}

struct HierarchyLine {
    line: usize,
    names: Vec<String>,
}

pub(super) struct Parser<'p> {
    path: &'p Path,
    warnings: Vec<Warning>,
    section: Section,
    name: String,
    mass: f64,
    length: f64,
    angle: Option<AngleUnit>,
    angle_line: usize,
    seen_root: Option<usize>,
    seen_bonedata: Option<usize>,
    seen_hierarchy: Option<usize>,
    order: Option<Vec<Dof>>,
    axis: Option<[Axis; 3]>,
    position: (DVec3, usize),
    orientation: (DVec3, usize),
    bones: Vec<BoneDraft>,
    open_bone: Option<BoneDraft>,
    hierarchy: Vec<HierarchyLine>,
    hierarchy_begun: Option<usize>,
    hierarchy_ended: bool,
}

impl<'p> Parser<'p> {
    pub(super) fn new(path: &'p Path) -> Self {
        Parser {
            path,
            warnings: Vec::new(),
            section: Section::Start,
            name: String::new(),
            mass: 1.0,
            length: 1.0,
            angle: None,
            angle_line: 0,
            seen_root: None,
            seen_bonedata: None,
            seen_hierarchy: None,
            order: None,
            axis: None,
            position: (DVec3::ZERO, 0),
            orientation: (DVec3::ZERO, 0),
            bones: Vec::new(),
            open_bone: None,
            hierarchy: Vec::new(),
            hierarchy_begun: None,
            hierarchy_ended: false,
        }
    }

    fn error(&self, line: usize, message: impl Into<String>) -> FormatError {
        FormatError::at(self.path, line, message)
    }

    /// The parser's usual complaint: `expected WHAT, found "TOKEN"` (quoted as read).
    fn expected(&self, line: usize, what: &str, token: &str) -> FormatError {
        self.error(line, format!("expected {what}, found {}", quote(token)))
    }

    fn warn(&mut self, line: usize, message: impl Into<String>) {
        self.warnings.push(Warning::at(self.path, line, message));
    }

    pub(super) fn run(mut self, text: &str) -> Result<Asf, FormatError> {
        for (line_no, raw) in numbered_lines(text) {
            if self.section == Section::Documentation && !raw.trim_start().starts_with(':') {
                continue;
            }
            let content = strip_comment(raw);
            let mut tokens = asf_tokens(content);
            let Some(first) = tokens.next() else {
                continue;
            };
            if let Some(keyword) = first.strip_prefix(':') {
                self.section_keyword(keyword, content, line_no)?;
                continue;
            }
            let rest: Vec<&str> = tokens.collect();
            match self.section {
                Section::Start => {
                    return Err(self.expected(
                        line_no,
                        "a section keyword such as `:version` or `:root`",
                        first,
                    ));
                }
                Section::Version | Section::Name => {
                    return Err(self.expected(
                        line_no,
                        "the next section keyword (a line starting with `:`)",
                        first,
                    ));
                }
                Section::Units => self.units_line(first, &rest, line_no)?,
                Section::Root => self.root_line(first, &rest, line_no)?,
                Section::Bonedata => self.bone_line(first, &rest, line_no)?,
                Section::Hierarchy => self.hierarchy_line(first, &rest, line_no)?,
                Section::Documentation | Section::Unknown => {}
            }
        }
        self.finish(text)
    }

    fn section_keyword(
        &mut self,
        keyword: &str,
        content: &str,
        line: usize,
    ) -> Result<(), FormatError> {
        if let Some(bone) = &self.open_bone {
            return Err(self.error(
                bone.line,
                format!(
                    "expected `end` for the bone that begins here, found the section `:{keyword}` on line {line}"
                ),
            ));
        }
        if self.hierarchy_begun.is_some() && !self.hierarchy_ended {
            return Err(self.error(
                self.hierarchy_begun.unwrap_or(line),
                format!(
                    "expected `end` for the :hierarchy that begins here, found `:{keyword}` on line {line}"
                ),
            ));
        }
        let lower = keyword.to_ascii_lowercase();
        let once = |seen: &mut Option<usize>, path: &Path| -> Result<(), FormatError> {
            match *seen {
                Some(first) => Err(FormatError::at(
                    path,
                    line,
                    format!(
                        "expected one `:{lower}` section, found a second one (the first is on line {first})"
                    ),
                )),
                None => {
                    *seen = Some(line);
                    Ok(())
                }
            }
        };
        self.section = match lower.as_str() {
            "version" => Section::Version,
            "name" => {
                // The name is the rest of the line, which may hold spaces.
                let after = content.trim_start();
                self.name = after
                    .get(1 + keyword.len()..)
                    .unwrap_or("")
                    .trim()
                    .to_string();
                Section::Name
            }
            "units" => Section::Units,
            "documentation" => Section::Documentation,
            "root" => {
                once(&mut self.seen_root, self.path)?;
                Section::Root
            }
            "bonedata" => {
                once(&mut self.seen_bonedata, self.path)?;
                Section::Bonedata
            }
            "hierarchy" => {
                once(&mut self.seen_hierarchy, self.path)?;
                Section::Hierarchy
            }
            "fully-specified" | "degrees" | "radians" => {
                return Err(self.error(
                    line,
                    format!(
                        "expected an ASF section such as `:root` or `:bonedata`, found the AMC header keyword {}",
                        quote(&format!(":{keyword}"))
                    ),
                ));
            }
            _ => {
                self.warn(
                    line,
                    format!(
                        "ignored the unknown section {}",
                        quote(&format!(":{keyword}"))
                    ),
                );
                Section::Unknown
            }
        };
        Ok(())
    }

    fn one_value<'t>(
        &self,
        key: &str,
        rest: &[&'t str],
        line: usize,
    ) -> Result<&'t str, FormatError> {
        match rest {
            [value] => Ok(value),
            [] => Err(self.error(line, format!("expected a value after `{key}`, found none"))),
            [_, extra, ..] => Err(self.error(
                line,
                format!(
                    "expected one value after `{key}`, found also {}",
                    quote(extra)
                ),
            )),
        }
    }

    fn positive(&self, key: &str, rest: &[&str], line: usize) -> Result<f64, FormatError> {
        let token = self.one_value(key, rest, line)?;
        let value = parse_magnitude(token, self.path, line, &format!("the {key} unit"))?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(self.expected(line, &format!("a positive {key} unit"), token))
        }
    }

    fn units_line(&mut self, key: &str, rest: &[&str], line: usize) -> Result<(), FormatError> {
        match key.to_ascii_lowercase().as_str() {
            "mass" => self.mass = self.positive("mass", rest, line)?,
            "length" => self.length = self.positive("length", rest, line)?,
            "angle" => {
                let token = self.one_value("angle", rest, line)?;
                self.angle = Some(match token.to_ascii_lowercase().as_str() {
                    "deg" | "degree" | "degrees" => AngleUnit::Degrees,
                    "rad" | "radian" | "radians" => AngleUnit::Radians,
                    _ => {
                        return Err(self.expected(line, "the angle unit `deg` or `rad`", token));
                    }
                });
                self.angle_line = line;
            }
            _ => self.warn(line, format!("ignored the unknown unit {}", quote(key))),
        }
        Ok(())
    }

    fn vector(&self, key: &str, rest: &[&str], line: usize) -> Result<DVec3, FormatError> {
        if rest.len() != 3 {
            return Err(self.error(
                line,
                format!("expected 3 numbers after `{key}`, found {}", rest.len()),
            ));
        }
        let mut v = [0.0; 3];
        for (slot, token) in v.iter_mut().zip(rest) {
            *slot = parse_magnitude(token, self.path, line, &format!("a `{key}` component"))?;
        }
        Ok(DVec3::from_array(v))
    }

    fn axis_order(&self, key: &str, token: &str, line: usize) -> Result<[Axis; 3], FormatError> {
        Axis::parse_order(token).ok_or_else(|| {
            self.expected(
                line,
                &format!("an axis order after `{key}` (X, Y and Z once each, e.g. `XYZ`)"),
                token,
            )
        })
    }

    fn root_line(&mut self, key: &str, rest: &[&str], line: usize) -> Result<(), FormatError> {
        match key.to_ascii_lowercase().as_str() {
            "order" => {
                let channel = DofWords {
                    one: "a root channel (TX TY TZ RX RY RZ)",
                    each: "root channel",
                };
                let order = self.distinct_dofs(rest, line, |dof| dof != Dof::L, channel)?;
                if order.len() != 6 {
                    return Err(self.error(
                        line,
                        format!(
                            "expected 6 root channels (TX TY TZ RX RY RZ in some order), found {}",
                            order.len()
                        ),
                    ));
                }
                self.order = Some(order);
            }
            "axis" => {
                let joined: String = rest.concat();
                self.axis = Some(self.axis_order("axis", &joined, line)?);
            }
            "position" => self.position = (self.vector("position", rest, line)?, line),
            "orientation" => self.orientation = (self.vector("orientation", rest, line)?, line),
            _ => self.warn(
                line,
                format!("ignored the unknown root keyword {}", quote(key)),
            ),
        }
        Ok(())
    }

    /// A line inside `:bonedata`: `begin` opens a bone, a number continues its `limits`, `end`
    /// closes it, and any other keyword sets one of its fields (`bone_keyword`).
    fn bone_line(&mut self, key: &str, rest: &[&str], line: usize) -> Result<(), FormatError> {
        let lower = key.to_ascii_lowercase();
        let Some(mut bone) = self.open_bone.take() else {
            if lower == "begin" {
                self.open_bone = Some(BoneDraft {
                    line,
                    ..BoneDraft::default()
                });
                return Ok(());
            }
            return Err(self.expected(line, "`begin` (the start of a bone)", key));
        };
        if bone.in_limits && key.parse::<f64>().is_ok() {
            if let Some((numbers, _)) = &mut bone.limits {
                for token in std::iter::once(&key).chain(rest) {
                    numbers.push(parse_extended(token, self.path, line, "a limit")?);
                }
            }
            self.open_bone = Some(bone);
            return Ok(());
        }
        bone.in_limits = false;
        if lower == "end" {
            let finished = self.finish_bone(bone)?;
            self.bones.push(finished);
            return Ok(());
        }
        self.bone_keyword(&mut bone, key, &lower, rest, line)?;
        self.open_bone = Some(bone);
        Ok(())
    }

    /// One field of the open bone; each may appear once.
    fn bone_keyword(
        &mut self,
        bone: &mut BoneDraft,
        key: &str,
        lower: &str,
        rest: &[&str],
        line: usize,
    ) -> Result<(), FormatError> {
        let duplicate = |first: Option<usize>| -> Result<(), FormatError> {
            match first {
                Some(first) => Err(FormatError::at(
                    self.path,
                    line,
                    format!(
                        "expected one `{lower}` in the bone, found a second one (the first is on line {first})"
                    ),
                )),
                None => Ok(()),
            }
        };
        match lower {
            "begin" => {
                return Err(self.error(
                    line,
                    format!(
                        "expected `end` for the bone that begins on line {}, found another `begin`",
                        bone.line
                    ),
                ));
            }
            "id" => {
                duplicate(bone.id.map(|(_, l)| l))?;
                let token = self.one_value("id", rest, line)?;
                bone.id = Some((parse_integer(token, self.path, line, "a bone id")?, line));
            }
            "name" => {
                duplicate(bone.name.as_ref().map(|(_, l)| *l))?;
                let token = self.one_value("name", rest, line)?;
                bone.name = Some((token.to_string(), line));
            }
            "direction" => {
                duplicate(bone.direction.map(|(_, l)| l))?;
                bone.direction = Some((self.vector("direction", rest, line)?, line));
            }
            "length" => {
                duplicate(bone.length.map(|(_, l)| l))?;
                bone.length = Some((self.bone_length(rest, line)?, line));
            }
            "axis" => {
                duplicate(bone.axis.map(|(_, _, l)| l))?;
                let (angles, order) = self.bone_axis(rest, line)?;
                bone.axis = Some((angles, order, line));
            }
            "dof" => {
                duplicate(bone.dofs.as_ref().map(|(_, l)| *l))?;
                bone.dofs = Some((self.dof_list(rest, line)?, line));
            }
            "limits" => {
                duplicate(bone.limits.as_ref().map(|(_, l)| *l))?;
                let mut numbers = Vec::new();
                for token in rest {
                    numbers.push(parse_extended(token, self.path, line, "a limit")?);
                }
                bone.limits = Some((numbers, line));
                bone.in_limits = true;
            }
            _ => {
                if key.parse::<f64>().is_ok() {
                    return Err(self.error(
                        line,
                        format!(
                            "expected a bone keyword (id, name, direction, length, axis, dof, limits, end), found the number {}",
                            quote(key)
                        ),
                    ));
                }
                self.warn(
                    line,
                    format!("ignored the unknown bone keyword {}", quote(key)),
                );
            }
        }
        Ok(())
    }

    /// `length L`, with L ≥ 0.
    fn bone_length(&self, rest: &[&str], line: usize) -> Result<f64, FormatError> {
        let token = self.one_value("length", rest, line)?;
        let length = parse_magnitude(token, self.path, line, "a bone length")?;
        if length < 0.0 {
            return Err(self.expected(line, "a bone length of 0 or more", token));
        }
        Ok(length)
    }

    /// `axis AX AY AZ ORDER`: three angles, then the order (which may be split into letters).
    fn bone_axis(&self, rest: &[&str], line: usize) -> Result<(DVec3, [Axis; 3]), FormatError> {
        if rest.len() < 4 {
            return Err(self.error(
                line,
                format!(
                    "expected 3 angles and an order after `axis` (e.g. `axis 0 0 20 XYZ`), found {} values",
                    rest.len()
                ),
            ));
        }
        let angles = self.vector("axis", &rest[..3], line)?;
        let order = self.axis_order("axis", &rest[3..].concat(), line)?;
        Ok((angles, order))
    }

    /// `dof rx ry …`: each dof once, in AMC value order.
    fn dof_list(&self, rest: &[&str], line: usize) -> Result<Vec<Dof>, FormatError> {
        let dof = DofWords {
            one: "a dof (rx ry rz tx ty tz l)",
            each: "dof",
        };
        self.distinct_dofs(rest, line, |_| true, dof)
    }

    /// Each token of `rest` as a dof that `accept`s, in order and each once (a root's `order`,
    /// a bone's `dof`); `words` name what was expected in the errors.
    fn distinct_dofs(
        &self,
        rest: &[&str],
        line: usize,
        accept: impl Fn(Dof) -> bool,
        words: DofWords,
    ) -> Result<Vec<Dof>, FormatError> {
        let mut dofs = Vec::with_capacity(rest.len().min(7));
        for token in rest {
            let dof = Dof::parse(token)
                .filter(|&dof| accept(dof))
                .ok_or_else(|| self.expected(line, words.one, token))?;
            if dofs.contains(&dof) {
                return Err(self.error(
                    line,
                    format!(
                        "expected each {} once, found {} twice",
                        words.each,
                        quote(token)
                    ),
                ));
            }
            dofs.push(dof);
        }
        Ok(dofs)
    }

    fn finish_bone(&mut self, bone: BoneDraft) -> Result<BoneDraft, FormatError> {
        let missing = |what: &str| {
            FormatError::at(
                self.path,
                bone.line,
                format!("expected `{what}` in the bone that begins here, found `end` without it"),
            )
        };
        let (name, name_line) = bone.name.as_ref().ok_or_else(|| missing("name"))?;
        bone.direction.ok_or_else(|| missing("direction"))?;
        bone.length.ok_or_else(|| missing("length"))?;
        bone.axis.ok_or_else(|| missing("axis"))?;
        if name.eq_ignore_ascii_case("root") {
            return Err(self.error(
                *name_line,
                "expected a bone name other than `root` (the root is not a bone)",
            ));
        }
        if let Some(other) = self
            .bones
            .iter()
            .find(|other| other.name.as_ref().is_some_and(|(n, _)| n == name))
        {
            return Err(self.error(
                *name_line,
                format!(
                    "expected a new bone name, found {} again (first defined on line {})",
                    quote(name),
                    other.line
                ),
            ));
        }
        let dof_count = bone.dofs.as_ref().map_or(0, |(d, _)| d.len());
        if let Some((numbers, limits_line)) = &bone.limits
            && numbers.len() != 2 * dof_count
        {
            let found = if numbers.len() % 2 == 0 {
                format!("{} limits", numbers.len() / 2)
            } else {
                format!("{} numbers (not pairs)", numbers.len())
            };
            return Err(self.error(
                *limits_line,
                format!(
                    "expected {dof_count} limits (one `(min max)` per dof of {}), found {found}",
                    quote(name)
                ),
            ));
        }
        if let (Some((id, id_line)), Some(other)) = (
            bone.id,
            self.bones.iter().find(|other| {
                other
                    .id
                    .is_some_and(|(i, _)| Some(i) == bone.id.map(|b| b.0))
            }),
        ) {
            let other_line = other.line;
            self.warn(
                id_line,
                format!("bone id {id} is also used by the bone on line {other_line}"),
            );
        }
        Ok(bone)
    }

    fn hierarchy_line(&mut self, key: &str, rest: &[&str], line: usize) -> Result<(), FormatError> {
        let lower = key.to_ascii_lowercase();
        if self.hierarchy_ended {
            return Err(self.expected(line, "nothing after the :hierarchy `end`", key));
        }
        if self.hierarchy_begun.is_none() {
            if lower == "begin" && rest.is_empty() {
                self.hierarchy_begun = Some(line);
                return Ok(());
            }
            return Err(self.expected(line, "`begin` to open the :hierarchy", key));
        }
        if lower == "end" && rest.is_empty() {
            self.hierarchy_ended = true;
            return Ok(());
        }
        let names = std::iter::once(key)
            .chain(rest.iter().copied())
            .map(str::to_string)
            .collect();
        self.hierarchy.push(HierarchyLine { line, names });
        Ok(())
    }

    fn finish(mut self, text: &str) -> Result<Asf, FormatError> {
        let end = last_line(text);
        if let Some(bone) = &self.open_bone {
            return Err(self.error(
                bone.line,
                "expected `end` for the bone that begins here, found the end of the file",
            ));
        }
        let root_line = self.seen_root.ok_or_else(|| {
            self.error(end, "expected a `:root` section, found the end of the file")
        })?;
        let order = self.order.clone().ok_or_else(|| {
            self.error(
                root_line,
                "expected `order` (e.g. `order TX TY TZ RX RY RZ`) in :root, found none",
            )
        })?;
        let axis = match self.axis {
            Some(axis) => axis,
            None => {
                self.warn(root_line, "no `axis` in :root; assuming XYZ");
                [Axis::X, Axis::Y, Axis::Z]
            }
        };
        let angle = match self.angle {
            Some(angle) => angle,
            None => {
                self.warn(
                    1,
                    "no `angle` in :units; assuming degrees (the Acclaim default)",
                );
                AngleUnit::Degrees
            }
        };
        let to_radians = angle.to_radians_factor();
        if self.position.0 != DVec3::ZERO {
            let line = self.position.1;
            self.warn(line, "the root position is not zero (CMU's is)");
        }
        if self.orientation.0 != DVec3::ZERO {
            let line = self.orientation.1;
            self.warn(line, "the root orientation is not zero (CMU's is)");
        }

        let mut bones = Vec::with_capacity(self.bones.len());
        let drafts = std::mem::take(&mut self.bones);
        for draft in drafts {
            bones.push(self.bone_from_draft(draft, to_radians)?);
        }

        let root_children = self.resolve_hierarchy(&mut bones, end)?;
        Ok(Asf {
            path: self.path.to_path_buf(),
            name: self.name,
            units: Units {
                mass: self.mass,
                length: self.length,
                angle,
            },
            root: AsfRoot {
                order,
                axis,
                position: self.position.0,
                orientation: self.orientation.0 * to_radians,
            },
            bones,
            root_children,
            warnings: self.warnings,
        })
    }

    fn bone_from_draft(
        &mut self,
        draft: BoneDraft,
        to_radians: f64,
    ) -> Result<AsfBone, FormatError> {
        // finish_bone checked that these are present; report rather than panic regardless.
        let missing = || FormatError::at(self.path, draft.line, "incomplete bone");
        let (name, _) = draft.name.ok_or_else(missing)?;
        let (direction, direction_line) = draft.direction.ok_or_else(missing)?;
        let (length, _) = draft.length.ok_or_else(missing)?;
        let (axis, axis_order, _) = draft.axis.ok_or_else(missing)?;
        let norm = direction.length();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(self.error(
                direction_line,
                format!(
                    "expected a non-zero direction for bone {}, found (0, 0, 0)",
                    quote(&name)
                ),
            ));
        }
        if (norm - 1.0).abs() > DIRECTION_TOLERANCE {
            self.warn(
                direction_line,
                format!(
                    "the direction of bone {} has length {norm}, not 1; normalised it",
                    quote(&name)
                ),
            );
        }
        let dofs = draft.dofs.map(|(d, _)| d).unwrap_or_default();
        let limits = match draft.limits {
            Some((numbers, _)) => numbers
                .chunks_exact(2)
                .zip(&dofs)
                .map(|(pair, dof)| {
                    let factor = if dof.is_rotation() { to_radians } else { 1.0 };
                    (pair[0] * factor, pair[1] * factor)
                })
                .collect(),
            None => vec![(f64::NEG_INFINITY, f64::INFINITY); dofs.len()],
        };
        Ok(AsfBone {
            id: draft.id.map(|(id, _)| id),
            name,
            direction: direction / norm,
            length,
            axis: axis * to_radians,
            axis_order,
            dofs,
            limits,
            parent: None,
            children: Vec::new(),
            line: draft.line,
        })
    }

    /// Sets parents and children from the `:hierarchy` lines and checks that they form one
    /// tree rooted at `root` that holds every bone. Returns the root's children.
    fn resolve_hierarchy(
        &self,
        bones: &mut [AsfBone],
        end: usize,
    ) -> Result<Vec<usize>, FormatError> {
        if let Some(begun) = self.hierarchy_begun
            && !self.hierarchy_ended
        {
            return Err(self.error(
                begun,
                "expected `end` for the :hierarchy that begins here, found the end of the file",
            ));
        }
        if self.seen_hierarchy.is_none() && !bones.is_empty() {
            return Err(self.error(
                end,
                "expected a `:hierarchy` section, found the end of the file",
            ));
        }
        let index: HashMap<&str, usize> = bones
            .iter()
            .enumerate()
            .map(|(i, bone)| (bone.name.as_str(), i))
            .collect();
        // None = root.
        let lookup = |name: &str, line: usize| -> Result<Option<usize>, FormatError> {
            if name == "root" {
                return Ok(None);
            }
            index.get(name).map(|&i| Some(i)).ok_or_else(|| {
                FormatError::at(
                    self.path,
                    line,
                    format!(
                        "expected a bone from :bonedata or `root`, found the unknown bone {}",
                        quote(name)
                    ),
                )
            })
        };
        let mut root_children = Vec::new();
        let mut parent_line: Vec<Option<usize>> = vec![None; bones.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); bones.len()];
        let mut parents: Vec<Option<usize>> = vec![None; bones.len()];
        for entry in &self.hierarchy {
            let Some((parent_name, child_names)) = entry.names.split_first() else {
                continue;
            };
            let parent = lookup(parent_name, entry.line)?;
            for child_name in child_names {
                let Some(child) = lookup(child_name, entry.line)? else {
                    return Err(self.error(
                        entry.line,
                        "expected child bones, found `root` as a child (the root has no parent)",
                    ));
                };
                if parent == Some(child) {
                    return Err(self.error(
                        entry.line,
                        format!(
                            "expected a bone other than {} as its own child",
                            quote(child_name)
                        ),
                    ));
                }
                if let Some(first) = parent_line[child] {
                    return Err(self.error(
                        entry.line,
                        format!(
                            "expected one parent for bone {}, found a second (it is already a child on line {first})",
                            quote(child_name)
                        ),
                    ));
                }
                parent_line[child] = Some(entry.line);
                parents[child] = parent;
                match parent {
                    None => root_children.push(child),
                    Some(p) => children[p].push(child),
                }
            }
        }
        for (bone, line) in bones.iter().zip(&parent_line) {
            if line.is_none() {
                return Err(self.error(
                    bone.line,
                    format!(
                        "expected bone {} to have a parent in :hierarchy, found it in no hierarchy line",
                        quote(&bone.name)
                    ),
                ));
            }
        }
        drop(index);
        self.check_reachable(bones, &root_children, &children, &parent_line, end)?;
        for ((bone, kids), parent) in bones.iter_mut().zip(children).zip(parents) {
            bone.children = kids;
            bone.parent = parent;
        }
        Ok(root_children)
    }

    /// Every bone has exactly one parent (`parent_line` says where it was given); the bones
    /// form a tree exactly when all are reachable from the root's children.
    fn check_reachable(
        &self,
        bones: &[AsfBone],
        root_children: &[usize],
        children: &[Vec<usize>],
        parent_line: &[Option<usize>],
        end: usize,
    ) -> Result<(), FormatError> {
        let mut reached = vec![false; bones.len()];
        let mut stack = root_children.to_vec();
        while let Some(bone) = stack.pop() {
            if let Some(seen) = reached.get_mut(bone)
                && !*seen
            {
                *seen = true;
                stack.extend(children[bone].iter().copied());
            }
        }
        match reached.iter().position(|r| !r) {
            Some(lost) => Err(self.error(
                parent_line[lost].unwrap_or(end),
                format!(
                    "expected a tree rooted at `root`, found a cycle through bone {}",
                    quote(&bones[lost].name)
                ),
            )),
            None => Ok(()),
        }
    }
}
