//! Test-only builders: small hand-made ASF skeletons and fitted skeletons.

use std::path::PathBuf;

use glam::DVec3;

use crate::formats::asf::{Asf, AsfBone, AsfRoot, Axis, Dof, Units};
use crate::formats::pinocchio::{FittedJoint, FittedSkeleton};

/// One joint of a made-up skeleton's table: name, parent name (`""` for the root), rest
/// position.
pub type JointRow = (&'static str, &'static str, [f64; 3]);

/// Reads a joint table: `name parent x y z` lines, `-` for the root's parent, `#` comments.
/// The tables are the tests' own files; a malformed line fails the test that reads it.
pub fn joint_table(text: &'static str) -> Vec<JointRow> {
    text.lines()
        .map(|line| line.split('#').next().unwrap_or("").trim())
        .filter(|line| !line.is_empty())
        .map(|line| {
            let f: Vec<&'static str> = line.split_whitespace().collect();
            assert_eq!(f.len(), 5, "joint table line `{line}`: name parent x y z");
            let n = |i: usize| -> f64 { f[i].parse().expect("a number") };
            let parent = if f[1] == "-" { "" } else { f[1] };
            (f[0], parent, [n(2), n(3), n(4)])
        })
        .collect()
}

/// One bone: name, parent name (`root` for the root), direction, length, `axis` in degrees
/// (order XYZ), rotation dofs.
pub struct Spec<'a> {
    pub name: &'a str,
    pub parent: &'a str,
    pub direction: [f64; 3],
    pub length: f64,
    pub axis_degrees: [f64; 3],
    pub dofs: &'a [Dof],
}

impl<'a> Spec<'a> {
    /// A bone of length 1 with no axis rotation and the three rotation dofs (`rx ry rz`):
    /// what most tests need, changed with the methods below.
    pub const fn bone(name: &'a str, parent: &'a str, direction: [f64; 3]) -> Spec<'a> {
        Spec {
            name,
            parent,
            direction,
            length: 1.0,
            axis_degrees: [0.0; 3],
            dofs: &[Dof::Rx, Dof::Ry, Dof::Rz],
        }
    }

    pub const fn length(mut self, length: f64) -> Spec<'a> {
        self.length = length;
        self
    }

    pub const fn axis(mut self, degrees: [f64; 3]) -> Spec<'a> {
        self.axis_degrees = degrees;
        self
    }

    pub const fn dofs(mut self, dofs: &'a [Dof]) -> Spec<'a> {
        self.dofs = dofs;
        self
    }
}

/// An `Asf` with the root at the origin, CMU root order and units, and the given bones in
/// the given (bonedata) order.
pub fn asf(specs: &[Spec]) -> Asf {
    let mut bones: Vec<AsfBone> = specs
        .iter()
        .enumerate()
        .map(|(i, spec)| AsfBone {
            id: Some(i as i64 + 1),
            name: spec.name.to_string(),
            direction: DVec3::from_array(spec.direction).normalize_or_zero(),
            length: spec.length,
            axis: DVec3::from_array(spec.axis_degrees) * (std::f64::consts::PI / 180.0),
            axis_order: [Axis::X, Axis::Y, Axis::Z],
            dofs: spec.dofs.to_vec(),
            limits: vec![(f64::NEG_INFINITY, f64::INFINITY); spec.dofs.len()],
            parent: None,
            children: Vec::new(),
            line: 0,
        })
        .collect();
    let mut root_children = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        if spec.parent == "root" {
            root_children.push(i);
        } else {
            let p = specs
                .iter()
                .position(|s| s.name == spec.parent)
                .expect("test skeleton: unknown parent");
            bones[i].parent = Some(p);
            bones[p].children.push(i);
        }
    }
    Asf {
        path: PathBuf::from("test.asf"),
        name: "test".to_string(),
        units: Units::cmu(),
        root: AsfRoot::cmu_at_origin(),
        bones,
        root_children,
        warnings: Vec::new(),
    }
}

/// A fitted skeleton from (position, parent) pairs.
pub fn fitted(joints: &[([f64; 3], Option<usize>)]) -> FittedSkeleton {
    FittedSkeleton {
        path: PathBuf::from("test_skeleton.out"),
        joints: joints
            .iter()
            .map(|(p, parent)| FittedJoint {
                position: DVec3::from_array(*p),
                parent: *parent,
            })
            .collect(),
    }
}

/// A small humanoid-like tree: two legs of two bones, a spine with a head and two arms.
/// Bonedata order; every bone points along a distinct direction.
pub fn small_humanoid() -> Asf {
    asf(&[
        Spec::bone("lfemur", "root", [0.3, -1.0, 0.0])
            .length(4.0)
            .axis([0.0, 0.0, 20.0]),
        Spec::bone("ltibia", "lfemur", [0.0, -1.0, 0.0])
            .length(4.0)
            .axis([0.0, 0.0, 20.0])
            .dofs(&[Dof::Rx]),
        Spec::bone("rfemur", "root", [-0.3, -1.0, 0.0])
            .length(4.0)
            .axis([0.0, 0.0, -20.0]),
        Spec::bone("rtibia", "rfemur", [0.0, -1.0, 0.0])
            .length(4.0)
            .axis([0.0, 0.0, -20.0])
            .dofs(&[Dof::Rx]),
        Spec::bone("spine", "root", [0.0, 1.0, 0.0]).length(3.0),
        Spec::bone("head", "spine", [0.0, 1.0, 0.1]),
        Spec::bone("larm", "spine", [1.0, 0.0, 0.0])
            .length(3.0)
            .axis([180.0, -30.0, -90.0]),
        Spec::bone("lhand", "larm", [1.0, 0.0, 0.0]).axis([0.0, 90.0, 90.0]),
        Spec::bone("rarm", "spine", [-1.0, 0.0, 0.0])
            .length(3.0)
            .axis([180.0, 30.0, 90.0]),
        Spec::bone("rhand", "rarm", [-1.0, 0.0, 0.0]).axis([0.0, -90.0, -90.0]),
    ])
}
