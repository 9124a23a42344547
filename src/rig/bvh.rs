//! BVH and the Acclaim model: a BVH read as an ASF skeleton with its AMC motion (so every
//! command that takes `--asf`/`--amc` takes `--bvh`), and a skeleton with its motion written as
//! a BVH (docs/formats.md, "BVH", and docs/math.md §1 for the ASF model).
//!
//! The two models differ in where a rotation lives. A BVH joint sits at the *start* of the
//! segments it turns: its rotation `R_j` moves its children's offsets, and its global rotation
//! is `G_j = G_parent R_j`. An ASF bone is the segment itself, from its parent's end to its own
//! end, turned by `G_k = G_p C_k M_k C_k^T`. So:
//! - BVH to ASF: joint `j` becomes bone `j` with `C = I`, `M_j = R_j`, running to the offset of
//!   its first child (or its `End Site`). Another child whose offset differs from the first gets
//!   a connector bone without dofs (it turns with `j`), named `PARENT-CHILD`, from the first
//!   child's offset to its own. The BVH root becomes the ASF root.
//! - ASF to BVH: bone `k` becomes joint `k` at the bone's start, with offset = the parent
//!   bone's rest vector and `R_k = C_k M_k C_k^T`, written as `Zrotation Yrotation Xrotation`.

use std::f64::consts::PI;
use std::path::Path;

use glam::{DQuat, DVec3, EulerRot};

use crate::formats::amc::{Amc, AmcFrame};
use crate::formats::asf::{AngleUnit, Asf, AsfBone, AsfRoot, Axis, Dof, Units};
use crate::formats::bvh::{Bvh, BvhJoint, Channel};
use crate::formats::error::Warning;
use crate::rig::motion::Motion;
use crate::rig::skeleton::Skeleton;

/// Metres per inch (`:units length L` makes an ASF unit `1/L` inch).
const METRES_PER_INCH: f64 = 0.0254;

/// The units a BVH's offsets may be in, in metres: BVH has no unit field, so the unit is the
/// one that makes the rest pose a person's height ([`guess_meters_per_unit`]).
const CANDIDATE_UNITS: [(f64, &str); 5] = [
    (1.0, "metres"),
    (0.01, "centimetres"),
    (0.001, "millimetres"),
    (METRES_PER_INCH, "inches"),
    (METRES_PER_INCH / 0.45, "CMU units (1/0.45 inch)"),
];

/// The height a guessed unit aims for (metres).
const PERSON_HEIGHT: f64 = 1.7;

/// A joint's position channel "moves" when it leaves the offset by more than this fraction of
/// the rest pose's height.
const MOVING_FRACTION: f64 = 1e-6;

/// The rest pose's height: the span in y of every joint and end site (file units).
pub fn rest_height(bvh: &Bvh) -> f64 {
    let mut positions: Vec<DVec3> = Vec::with_capacity(bvh.joints.len());
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for joint in &bvh.joints {
        let base = joint.parent.map_or(DVec3::ZERO, |p| positions[p]);
        let p = base + joint.offset;
        positions.push(p);
        for q in std::iter::once(p).chain(joint.end_site.map(|e| p + e)) {
            low = low.min(q.y);
            high = high.max(q.y);
        }
    }
    if high >= low { high - low } else { 0.0 }
}

/// Metres per file unit for a BVH: among metres, centimetres, millimetres, inches and CMU's
/// unit, the one that makes the rest height nearest 1.7 m (ratio on a log scale); metres when
/// the rest pose is flat. Returns the unit and its name.
pub fn guess_meters_per_unit(bvh: &Bvh) -> (f64, &'static str) {
    let height = rest_height(bvh);
    if !(height > 0.0 && height.is_finite()) {
        return CANDIDATE_UNITS[0];
    }
    let misfit = |unit: f64| (height * unit / PERSON_HEIGHT).ln().abs();
    CANDIDATE_UNITS
        .iter()
        .copied()
        .min_by(|a, b| misfit(a.0).total_cmp(&misfit(b.0)))
        .unwrap_or(CANDIDATE_UNITS[0])
}

/// A name the ASF and AMC readers take back as one token: whitespace, parentheses, commas and
/// `#` become `_`; the ASF's reserved `root` gets a suffix.
fn acclaim_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_whitespace() || matches!(c, '(' | ')' | ',' | '#') {
                '_'
            } else {
                c
            }
        })
        .collect();
    if clean.eq_ignore_ascii_case("root") {
        format!("{clean}_joint")
    } else {
        clean
    }
}

/// The dof of a rotation channel.
fn rotation_dof(channel: Channel) -> Option<Dof> {
    match channel {
        Channel::Xrotation => Some(Dof::Rx),
        Channel::Yrotation => Some(Dof::Ry),
        Channel::Zrotation => Some(Dof::Rz),
        _ => None,
    }
}

/// Where an ASF value comes from in a BVH frame line.
#[derive(Clone, Copy)]
struct Source {
    value: usize,
    /// Subtracted before use (the root offset from an absolute root position).
    minus: f64,
    radians: bool,
}

/// The ASF bones as they are made, with where each bone's AMC values come from.
#[derive(Default)]
struct AcclaimBones {
    bones: Vec<AsfBone>,
    sources: Vec<Vec<Source>>,
    root_children: Vec<usize>,
    names: Vec<String>,
    /// Per BVH joint, its ASF bone (`None` for the root).
    bone_of: Vec<Option<usize>>,
}

impl AcclaimBones {
    /// `wanted`, or `wanted_2`, `wanted_3`, … when a bone already has the name.
    fn unique(&mut self, wanted: String) -> String {
        let mut name = wanted.clone();
        let mut n = 2;
        while self.names.contains(&name) {
            name = format!("{wanted}_{n}");
            n += 1;
        }
        self.names.push(name.clone());
        name
    }

    /// Adds `bone` under its parent (or the root) and returns its index.
    fn push(&mut self, bone: AsfBone, source: Vec<Source>) -> usize {
        let index = self.bones.len();
        match bone.parent {
            Some(p) => self.bones[p].children.push(index),
            None => self.root_children.push(index),
        }
        self.bones.push(bone);
        self.sources.push(source);
        index
    }
}

/// A BVH as an ASF skeleton and its AMC motion (frame `i` of the BVH is AMC frame `i + 1`).
/// `meters_per_unit` sets the ASF `:units length` (`None`: [`guess_meters_per_unit`]).
/// The warnings say what the Acclaim model cannot hold (a joint whose position channels move).
pub fn acclaim_from_bvh(bvh: &Bvh, meters_per_unit: Option<f64>) -> (Asf, Amc) {
    let (asf, sources, root_sources) = acclaim_parts(bvh, meters_per_unit);
    let frames = amc_frames(bvh, &root_sources, &sources.sources);
    let amc = Amc {
        path: bvh.path.clone(),
        angle: AngleUnit::Degrees,
        frames,
        warnings: Vec::new(),
    };
    (asf, amc)
}

/// A BVH's skeleton as an ASF ([`acclaim_from_bvh`] without the motion) and, per BVH joint,
/// the index in `asf.bones` of the bone it became (`None` for the root, which is the ASF root).
/// The other bones are the connectors of the module docs.
pub fn acclaim_skeleton(bvh: &Bvh, meters_per_unit: Option<f64>) -> (Asf, Vec<Option<usize>>) {
    let (asf, made, _) = acclaim_parts(bvh, meters_per_unit);
    (asf, made.bone_of)
}

/// The ASF of a BVH, the bones' value sources (their `bones` moved into the ASF) and the root's.
fn acclaim_parts(
    bvh: &Bvh,
    meters_per_unit: Option<f64>,
) -> (Asf, AcclaimBones, [Option<Source>; 6]) {
    let unit = meters_per_unit.unwrap_or_else(|| guess_meters_per_unit(bvh).0);
    let mut made = acclaim_bones(bvh);
    let (root, root_sources) = acclaim_root(&bvh.joints[0]);
    let asf = Asf {
        path: bvh.path.clone(),
        name: acclaim_name(&bvh.joints[0].name),
        units: Units {
            mass: 1.0,
            length: METRES_PER_INCH / unit,
            angle: AngleUnit::Degrees,
        },
        root,
        bones: std::mem::take(&mut made.bones),
        root_children: std::mem::take(&mut made.root_children),
        warnings: moving_joint_warnings(bvh),
    };
    (asf, made, root_sources)
}

/// One ASF bone per non-root BVH joint, along the joint's principal child, plus a connector
/// bone wherever a joint does not start where its parent's bone ends.
fn acclaim_bones(bvh: &Bvh) -> AcclaimBones {
    let mut made = AcclaimBones {
        bone_of: vec![None; bvh.joints.len()],
        ..AcclaimBones::default()
    };
    let principal = |j: &BvhJoint| -> DVec3 {
        match j.children.first() {
            Some(&c) => bvh.joints[c].offset,
            None => j.end_site.unwrap_or(DVec3::ZERO),
        }
    };
    for (j, joint) in bvh.joints.iter().enumerate().skip(1) {
        let parent_joint = joint.parent.unwrap_or(0);
        let parent_bone = made.bone_of[parent_joint];
        let start = if parent_joint == 0 {
            DVec3::ZERO
        } else {
            principal(&bvh.joints[parent_joint])
        };
        let gap = joint.offset - start;
        let parent = if gap == DVec3::ZERO {
            parent_bone
        } else {
            // The child's namespace is left out: `mixamorig:Hips-mixamorig:LeftUpLeg` would read
            // as the thigh (docs/math.md §11.1 drops what comes before the last `:`).
            let child = joint.name.rsplit([':', '|']).next().unwrap_or(&joint.name);
            let name = made.unique(format!(
                "{}-{}",
                acclaim_name(&bvh.joints[parent_joint].name),
                acclaim_name(child)
            ));
            let connector = segment_bone(name, gap, parent_bone, Vec::new(), joint.line);
            Some(made.push(connector, Vec::new()))
        };
        let (dofs, source) = rotation_sources(joint);
        let name = made.unique(acclaim_name(&joint.name));
        let bone = segment_bone(name, principal(joint), parent, dofs, joint.line);
        made.bone_of[j] = Some(made.push(bone, source));
    }
    made
}

/// A joint's rotation dofs in ASF order and the frame values they read.
fn rotation_sources(joint: &BvhJoint) -> (Vec<Dof>, Vec<Source>) {
    // BVH lists `Zrotation Yrotation Xrotation` for R = Rz Ry Rx (the last listed turns
    // first); an ASF dof list names the first-applied first (docs/math.md eq. (2)).
    let rotations: Vec<(Channel, usize)> = joint
        .channels
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_rotation())
        .map(|(i, c)| (*c, joint.first_value + i))
        .rev()
        .collect();
    let dofs = rotations
        .iter()
        .filter_map(|(c, _)| rotation_dof(*c))
        .collect();
    let source = rotations
        .iter()
        .map(|&(_, value)| Source {
            value,
            minus: 0.0,
            radians: true,
        })
        .collect();
    (dofs, source)
}

/// The AMC frames: each BVH frame line read through the root's and the bones' sources.
fn amc_frames(
    bvh: &Bvh,
    root_sources: &[Option<Source>],
    sources: &[Vec<Source>],
) -> Vec<AmcFrame> {
    (0..bvh.frame_count())
        .map(|i| {
            let values = bvh.frame(i);
            let read = |s: &Source| {
                let v = values.get(s.value).copied().unwrap_or(0.0) - s.minus;
                if s.radians { v * PI / 180.0 } else { v }
            };
            let mut root = [0.0; 6];
            for (slot, source) in root.iter_mut().zip(root_sources) {
                *slot = source.as_ref().map_or(0.0, read);
            }
            AmcFrame {
                number: i as u64 + 1,
                line: bvh.frame_lines[i],
                root,
                bones: sources
                    .iter()
                    .map(|s| s.iter().map(read).collect())
                    .collect(),
            }
        })
        .collect()
}

/// A bone without an axis turn running along `vector` (direction +y when it has no length).
fn segment_bone(
    name: String,
    vector: DVec3,
    parent: Option<usize>,
    dofs: Vec<Dof>,
    line: usize,
) -> AsfBone {
    let length = vector.length();
    let direction = if length > 0.0 {
        vector / length
    } else {
        DVec3::Y
    };
    AsfBone {
        id: None,
        name,
        direction,
        length,
        axis: DVec3::ZERO,
        axis_order: [Axis::X, Axis::Y, Axis::Z],
        limits: vec![(f64::NEG_INFINITY, f64::INFINITY); dofs.len()],
        dofs,
        parent,
        children: Vec::new(),
        line,
    }
}

/// The ASF root of a BVH root joint, and where each of its six values comes from: the root
/// translation is the position channel minus the OFFSET (a position channel replaces the
/// offset, as MotionBuilder and three.js read it, and the ASF `position` keeps the rest), the
/// rotations in first-applied-first order, missing ones 0.
fn acclaim_root(joint: &BvhJoint) -> (AsfRoot, [Option<Source>; 6]) {
    let mut order = vec![Dof::Tx, Dof::Ty, Dof::Tz];
    let mut sources: [Option<Source>; 6] = [None; 6];
    for (i, channel) in joint.channels.iter().enumerate() {
        if !channel.is_rotation() {
            let axis = channel.axis();
            sources[axis] = Some(Source {
                value: joint.first_value + i,
                minus: joint.offset[axis],
                radians: false,
            });
        }
    }
    for (i, channel) in joint.channels.iter().enumerate().rev() {
        if let Some(dof) = rotation_dof(*channel) {
            sources[order.len()] = Some(Source {
                value: joint.first_value + i,
                minus: 0.0,
                radians: true,
            });
            order.push(dof);
        }
    }
    for dof in [Dof::Rx, Dof::Ry, Dof::Rz] {
        if !order.contains(&dof) {
            order.push(dof);
        }
    }
    let root = AsfRoot {
        order,
        axis: [Axis::X, Axis::Y, Axis::Z],
        position: joint.offset,
        orientation: DVec3::ZERO,
    };
    (root, sources)
}

/// One warning per non-root joint whose position channels leave its OFFSET: the ASF model has
/// fixed bone lengths, so such a joint keeps its offset.
fn moving_joint_warnings(bvh: &Bvh) -> Vec<Warning> {
    let tolerance = MOVING_FRACTION * rest_height(bvh).max(1e-300);
    let mut warnings = Vec::new();
    for joint in bvh.joints.iter().skip(1) {
        let mut largest: f64 = 0.0;
        for (i, channel) in joint.channels.iter().enumerate() {
            if channel.is_rotation() {
                continue;
            }
            for frame in 0..bvh.frame_count() {
                let value = bvh.frame(frame)[joint.first_value + i];
                largest = largest.max((value - joint.offset[channel.axis()]).abs());
            }
        }
        if largest > tolerance {
            warnings.push(Warning::at(
                &bvh.path,
                joint.line,
                format!(
                    "the position channels of joint `{}` move it up to {largest} from its OFFSET; \
                     bones keep their rest length here, so the joint stays at its OFFSET",
                    joint.name
                ),
            ));
        }
    }
    warnings
}

/// The channels every written joint has: rotations as `Zrotation Yrotation Xrotation`
/// (`R = Rz Ry Rx`, the MotionBuilder order of the CMU conversion), the root's positions first.
const ROTATIONS: [Channel; 3] = [Channel::Zrotation, Channel::Yrotation, Channel::Xrotation];

/// `R = Rz(z) Ry(y) Rx(x)` as the degrees `[z, y, x]`.
fn zyx_degrees(rotation: DQuat) -> [f64; 3] {
    let (z, y, x) = rotation.normalize().to_euler(EulerRot::ZYX);
    [z.to_degrees(), y.to_degrees(), x.to_degrees()]
}

/// A skeleton and its motion as a BVH (module docs): joint `k` is bone `k`, the root first,
/// each at the start of its bone; leaves get an `End Site` at their end. One frame per motion
/// frame, `frame_time` seconds apart.
pub fn bvh_from_motion(skeleton: &Skeleton, motion: &Motion, frame_time: f64, path: &Path) -> Bvh {
    let n = skeleton.len();
    let mut joints: Vec<BvhJoint> = Vec::with_capacity(n);
    let mut first_value = 0;
    for (k, bone) in skeleton.bones.iter().enumerate() {
        let mut channels = Vec::with_capacity(6);
        if k == 0 {
            channels.extend([Channel::Xposition, Channel::Yposition, Channel::Zposition]);
        }
        channels.extend(ROTATIONS);
        let offset = match bone.parent {
            None => skeleton.root_position,
            Some(p) => skeleton.bones[p].offset(),
        };
        joints.push(BvhJoint {
            name: bone.name.clone(),
            parent: bone.parent,
            children: bone.children.clone(),
            offset,
            first_value,
            end_site: (bone.children.is_empty() && k > 0).then(|| bone.offset()),
            line: 0,
            channels,
        });
        first_value += joints[k].channels.len();
    }
    let mut local = motion.new_local_pose();
    let mut values = Vec::with_capacity(motion.len() * first_value);
    for i in 0..motion.len() {
        motion.frame(i, &mut local);
        let p = skeleton.root_position + local.root_translation;
        values.extend([p.x, p.y, p.z]);
        values.extend(zyx_degrees(local.rotations[0]));
        for (k, bone) in skeleton.bones.iter().enumerate().skip(1) {
            // R_k = C_k M_k C_k^T: the bone's turn in its parent's frame (module docs).
            let r = bone.axis * local.rotations[k] * bone.axis.conjugate();
            values.extend(zyx_degrees(r));
        }
    }
    Bvh {
        path: path.to_path_buf(),
        joints,
        frame_time,
        channel_count: first_value,
        values,
        frame_lines: (0..motion.len()).map(|i| i + 1).collect(),
        warnings: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::bvh::write_bvh;
    use crate::rig::fk::{GlobalPose, Rig};
    use crate::rig::motion::FrameRange;
    use crate::rig::testing::small_humanoid;

    /// Two joints under the root, the second with a sideways child: the connector case.
    const BRANCHED: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 1 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n JOINT Spine\n {\n  OFFSET 0 0.5 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  JOINT Neck\n  {\n   OFFSET 0 1 0\n   CHANNELS 3 Zrotation Yrotation Xrotation\n   End Site\n   {\n    OFFSET 0 0.3 0\n   }\n  }\n  JOINT Arm\n  {\n   OFFSET 0.4 0.9 0\n   CHANNELS 3 Zrotation Yrotation Xrotation\n   End Site\n   {\n    OFFSET 0.6 0 0\n   }\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.01\n0 1 0 0 0 0 0 0 0 0 0 0 0 0 0\n0.5 1.1 -0.2 10 20 30 40 -50 60 5 -15 25 -70 10 80\n";

    /// BVH forward kinematics written out independently: `G_j = G_parent R_j`,
    /// `p_j = p_parent + G_parent offset_j`, `R = product of the channels in listed order`.
    fn bvh_fk(bvh: &Bvh, frame: usize) -> Vec<DVec3> {
        let values = bvh.frame(frame);
        let mut rotations: Vec<DQuat> = Vec::new();
        let mut positions: Vec<DVec3> = Vec::new();
        let mut out = Vec::new();
        for joint in &bvh.joints {
            let mut r = DQuat::IDENTITY;
            let mut position = None;
            for (i, c) in joint.channels.iter().enumerate() {
                let v = values[joint.first_value + i];
                match c {
                    Channel::Xrotation => r *= DQuat::from_rotation_x(v.to_radians()),
                    Channel::Yrotation => r *= DQuat::from_rotation_y(v.to_radians()),
                    Channel::Zrotation => r *= DQuat::from_rotation_z(v.to_radians()),
                    _ => position.get_or_insert(joint.offset)[c.axis()] = v,
                }
            }
            let (g, p) = match joint.parent {
                None => (r, position.unwrap_or(joint.offset)),
                Some(q) => (rotations[q] * r, positions[q] + rotations[q] * joint.offset),
            };
            rotations.push(g);
            positions.push(p);
            out.push(p);
            if let Some(end) = joint.end_site {
                out.push(p + g * end);
            }
        }
        out
    }

    /// The ASF FK of the same points: every bone's end, for the joints and end sites above.
    fn acclaim_points(asf: &Asf, amc: &Amc, frame: usize) -> Vec<DVec3> {
        let skeleton = Skeleton::from_asf(asf).unwrap();
        let motion = Motion::from_amc(&skeleton, amc, FrameRange::ALL).unwrap();
        unadapted_pose(&skeleton, &motion, frame).ends
    }

    /// Frame `frame` of `motion` posed on the unadapted skeleton, the root where the AMC puts it.
    fn unadapted_pose(skeleton: &Skeleton, motion: &Motion, frame: usize) -> GlobalPose {
        let rig = Rig::unadapted(skeleton);
        let mut local = motion.new_local_pose();
        motion.frame(frame, &mut local);
        let mut pose = rig.new_pose();
        rig.pose_with_root(
            &local,
            skeleton.root_position + local.root_translation,
            &mut pose,
        );
        pose
    }

    #[test]
    fn a_bvh_read_as_acclaim_has_the_same_joint_positions() {
        let bvh = Bvh::parse(BRANCHED, Path::new("b.bvh")).unwrap();
        let (asf, amc) = acclaim_from_bvh(&bvh, Some(1.0));
        let names: Vec<&str> = asf.bones.iter().map(|b| b.name.as_str()).collect();
        // Spine sits 0.5 above the root point: a connector from the root carries it there.
        assert_eq!(names, ["Hips-Spine", "Spine", "Neck", "Spine-Arm", "Arm"]);
        for frame in 0..2 {
            let expected = bvh_fk(&bvh, frame);
            let ends = acclaim_points(&asf, &amc, frame);
            // Both: Hips, Spine, Neck, Neck's end site, Arm, Arm's end site.
            assert_eq!(ends.len(), expected.len());
            for (e, g) in expected.iter().zip(ends) {
                assert!((*e - g).length() < 1e-12, "frame {frame}: {e} vs {g}");
            }
        }
    }

    #[test]
    fn acclaim_written_as_bvh_has_the_same_joint_positions() {
        let asf = small_humanoid();
        let skeleton = Skeleton::from_asf(&asf).unwrap();
        let rotations: Vec<DQuat> = (0..2 * skeleton.len())
            .map(|i| DQuat::from_euler(EulerRot::XYZ, 0.1 * i as f64, -0.2, 0.05 * i as f64))
            .collect();
        let motion = Motion::from_parts(
            "m.amc".into(),
            skeleton.len(),
            vec![1, 2],
            vec![DVec3::ZERO, DVec3::new(1.0, 0.5, -2.0)],
            rotations,
        )
        .unwrap();
        let bvh = bvh_from_motion(&skeleton, &motion, 1.0 / 120.0, Path::new("o.bvh"));
        let bvh = Bvh::parse(&write_bvh(&bvh), Path::new("o.bvh")).unwrap();
        for frame in 0..2 {
            let pose = unadapted_pose(&skeleton, &motion, frame);
            // BVH joints sit at bone starts, leaf end sites at bone ends.
            let points = bvh_fk(&bvh, frame);
            let mut expected = Vec::new();
            for (k, bone) in skeleton.bones.iter().enumerate() {
                expected.push(pose.starts[k]);
                if bone.children.is_empty() && k > 0 {
                    expected.push(pose.ends[k]);
                }
            }
            assert_eq!(points.len(), expected.len());
            for (p, e) in points.iter().zip(&expected) {
                assert!((*p - *e).length() < 1e-9, "frame {frame}: {p} vs {e}");
            }
        }
    }

    #[test]
    fn connectors_leave_the_childs_namespace_out_and_joints_know_their_bones() {
        // Mixamo-style: the legs start off the root, so each hangs from a connector.
        let text = BRANCHED
            .replace("Hips", "mixamorig:Hips")
            .replace("JOINT Spine", "JOINT mixamorig:LeftUpLeg");
        let bvh = Bvh::parse(&text, Path::new("m.bvh")).unwrap();
        let (asf, bone_of) = acclaim_skeleton(&bvh, Some(1.0));
        let names: Vec<&str> = asf.bones.iter().map(|b| b.name.as_str()).collect();
        assert_eq!(names[0], "mixamorig:Hips-LeftUpLeg");
        // `mixamorig:Hips-mixamorig:LeftUpLeg` would read as the thigh.
        assert_eq!(crate::rig::names::role_of(names[0]), None);
        assert_eq!(bone_of[0], None);
        for (j, joint) in bvh.joints.iter().enumerate().skip(1) {
            assert_eq!(asf.bones[bone_of[j].unwrap()].name, joint.name);
        }
    }

    #[test]
    fn the_unit_is_guessed_from_the_rest_height() {
        let bvh = Bvh::parse(BRANCHED, Path::new("b.bvh")).unwrap();
        // From the root at y = 1 up to the Neck's end: 1.8 units, so metres.
        assert_eq!(guess_meters_per_unit(&bvh).0, 1.0);
        let tall = BRANCHED.replace("OFFSET 0 1 0\n   CHANNELS", "OFFSET 0 170 0\n   CHANNELS");
        let bvh = Bvh::parse(&tall, Path::new("b.bvh")).unwrap();
        assert_eq!(guess_meters_per_unit(&bvh).0, 0.01);
    }
}
