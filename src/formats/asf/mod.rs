//! ASF (Acclaim skeleton file): units, root, bones and hierarchy. See `docs/formats.md`.
//!
//! The reader works by keyword, never by line position (producers reorder the fields), treats
//! parentheses and commas as whitespace, and stores every angle in radians.
//!
//! This file holds the ASF's types; [`read`] is the reader ([`Asf::parse`]), [`write`] the
//! writer ([`write_asf`]).

mod read;
mod write;

pub use write::write_asf;

use std::path::PathBuf;

use glam::DVec3;

use super::error::Warning;
use super::text::FileKind;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AngleUnit {
    Degrees,
    Radians,
}

impl AngleUnit {
    /// The factor that turns a value in this unit into radians.
    pub fn to_radians_factor(self) -> f64 {
        match self {
            AngleUnit::Degrees => std::f64::consts::PI / 180.0,
            AngleUnit::Radians => 1.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "X",
            Axis::Y => "Y",
            Axis::Z => "Z",
        }
    }

    /// An order such as `XYZ` (any case): the three axes, each once.
    pub fn parse_order(token: &str) -> Option<[Axis; 3]> {
        let mut axes = [Axis::X; 3];
        let mut count = 0;
        for c in token.chars() {
            let axis = match c.to_ascii_uppercase() {
                'X' => Axis::X,
                'Y' => Axis::Y,
                'Z' => Axis::Z,
                _ => return None,
            };
            if count == 3 || axes[..count].contains(&axis) {
                return None;
            }
            axes[count] = axis;
            count += 1;
        }
        (count == 3).then_some(axes)
    }

    pub fn order_name(order: &[Axis; 3]) -> String {
        order.iter().map(|axis| axis.name()).collect()
    }
}

/// A degree of freedom: the meaning of one AMC value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dof {
    Rx,
    Ry,
    Rz,
    Tx,
    Ty,
    Tz,
    /// `l`: a change of bone length. Kept; the rig treats it as 0.
    L,
}

impl Dof {
    /// `rx`, `TX`, `l`, ... in any case.
    pub fn parse(token: &str) -> Option<Dof> {
        Some(match token.to_ascii_lowercase().as_str() {
            "rx" => Dof::Rx,
            "ry" => Dof::Ry,
            "rz" => Dof::Rz,
            "tx" => Dof::Tx,
            "ty" => Dof::Ty,
            "tz" => Dof::Tz,
            "l" => Dof::L,
            _ => return None,
        })
    }

    /// The lowercase name used in bone `dof` lines.
    pub fn name(self) -> &'static str {
        match self {
            Dof::Rx => "rx",
            Dof::Ry => "ry",
            Dof::Rz => "rz",
            Dof::Tx => "tx",
            Dof::Ty => "ty",
            Dof::Tz => "tz",
            Dof::L => "l",
        }
    }

    /// Whether the value is an angle (converted to radians on reading).
    pub fn is_rotation(self) -> bool {
        matches!(self, Dof::Rx | Dof::Ry | Dof::Rz)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Units {
    pub mass: f64,
    pub length: f64,
    /// The unit the file's angles were in (stored values are radians regardless).
    pub angle: AngleUnit,
}

impl Units {
    /// The units the CMU files declare (`mass 1.0`, `length 0.45`, `angle deg`): what a
    /// skeleton marionette builds itself says, so that it reads like the files it sits beside.
    pub fn cmu() -> Units {
        Units {
            mass: 1.0,
            length: 0.45,
            angle: AngleUnit::Degrees,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct AsfRoot {
    /// The 6 root channels in AMC value order, e.g. `[Tx, Ty, Tz, Rx, Ry, Rz]`.
    pub order: Vec<Dof>,
    /// Order in which the root rotations are applied (fixed axes), e.g. XYZ.
    pub axis: [Axis; 3],
    pub position: DVec3,
    /// Radians.
    pub orientation: DVec3,
}

impl AsfRoot {
    /// A root at the origin with CMU's channel order (`TX TY TZ RX RY RZ`, axis XYZ).
    pub fn cmu_at_origin() -> AsfRoot {
        AsfRoot {
            order: vec![Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz],
            axis: [Axis::X, Axis::Y, Axis::Z],
            position: DVec3::ZERO,
            orientation: DVec3::ZERO,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct AsfBone {
    pub id: Option<i64>,
    pub name: String,
    /// Unit vector in the global frame, rest pose (normalised, with a warning if it was not).
    pub direction: DVec3,
    pub length: f64,
    /// The `axis` angles, radians.
    pub axis: DVec3,
    /// e.g. XYZ: rotations about fixed axes, X first.
    pub axis_order: [Axis; 3],
    /// In AMC value order.
    pub dofs: Vec<Dof>,
    /// One per dof, in file units except that rotations are in radians; may be infinite.
    pub limits: Vec<(f64, f64)>,
    /// Index into [`Asf::bones`]; `None` when the parent is the root.
    pub parent: Option<usize>,
    /// In `:hierarchy` file order.
    pub children: Vec<usize>,
    /// Line of the bone's `begin`.
    pub line: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Asf {
    pub path: PathBuf,
    pub name: String,
    pub units: Units,
    pub root: AsfRoot,
    /// In `:bonedata` order (CMU: parents before children).
    pub bones: Vec<AsfBone>,
    /// In `:hierarchy` file order.
    pub root_children: Vec<usize>,
    pub warnings: Vec<Warning>,
}

text_format! {
    /// Parses ASF text; `path` only names the source in messages.
    Asf, FileKind::Asf, |text, path| read::Parser::new(path).run(text)
}

impl Asf {
    pub fn bone_index(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|bone| bone.name == name)
    }

    /// Bone indices with every parent before its children: bonedata order when it already is,
    /// otherwise a depth-first walk of the hierarchy in file order.
    pub fn topological_order(&self) -> Vec<usize> {
        let in_order = self
            .bones
            .iter()
            .enumerate()
            .all(|(i, bone)| bone.parent.is_none_or(|p| p < i));
        if in_order {
            return (0..self.bones.len()).collect();
        }
        let mut order = Vec::with_capacity(self.bones.len());
        let mut stack: Vec<usize> = self.root_children.iter().rev().copied().collect();
        while let Some(bone) = stack.pop() {
            order.push(bone);
            if let Some(b) = self.bones.get(bone) {
                stack.extend(b.children.iter().rev().copied());
            }
        }
        order
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_orders_are_permutations_of_xyz() {
        assert_eq!(Axis::parse_order("zyx"), Some([Axis::Z, Axis::Y, Axis::X]));
        assert_eq!(Axis::parse_order("XXY"), None);
        assert_eq!(Axis::parse_order("XY"), None);
        assert_eq!(Axis::parse_order("XYZX"), None);
    }
}
