//! The skeleton model built from an ASF: bones parent-before-child with their rest directions,
//! lengths and axis frames `C` (docs/math.md §1).

use std::path::PathBuf;

use glam::{DMat3, DQuat, DVec3};

use crate::formats::asf::{Asf, Axis, Dof};
use crate::rig::RigError;

/// Metres per inch; ASF `:units length L` means one file unit is `1/L` inches (docs/formats.md,
/// "CMU's skeletons").
const METRES_PER_INCH: f64 = 0.0254;

/// One rotation channel of an AMC line: the axis it turns about and the index of its value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RotationChannel {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Index of the value in the bone's AMC values (for the root: in the 6 root values).
    pub value: usize,
}

/// One bone. Bone 0 of a [`Skeleton`] is the root: length 0, direction 0, axis identity.
#[derive(Clone, Debug)]
pub struct Bone {
    /// The ASF name, `root` for bone 0.
    pub name: String,
    /// The ASF `id` (0 for the root).
    pub id: Option<i64>,
    /// Index into `Asf::bones` (and `AmcFrame::bones`); `None` for the root.
    pub asf_index: Option<usize>,
    /// Index into `Skeleton::bones`; `None` only for the root. Always smaller than the bone's own index.
    pub parent: Option<usize>,
    /// Children in ASF bonedata order.
    pub children: Vec<usize>,
    /// Unit rest direction in the global frame (zero for the root).
    pub direction: DVec3,
    /// Rest length in file units (0 for the root).
    pub length: f64,
    /// The axis frame `C` as a rotation (docs/math.md eq. (1)).
    pub axis: DQuat,
    /// The rotation dofs in AMC value order; translation and length dofs are not rotations and
    /// are not used by the rig (CMU bones have none).
    pub rotation_channels: Vec<RotationChannel>,
}

impl Bone {
    /// The rest offset from the bone's start to its end: `length * direction`.
    pub fn offset(&self) -> DVec3 {
        self.direction * self.length
    }

    /// `C` as a matrix.
    pub fn axis_matrix(&self) -> DMat3 {
        DMat3::from_quat(self.axis)
    }

    /// The local rotation `M` of this bone from its AMC values: the rotations composed in dof
    /// order, the first token applied first (`rx ry rz` gives `Rz * Ry * Rx`); a missing value
    /// counts as 0. Implements docs/math.md eq. (2).
    pub fn local_rotation(&self, values: &[f64]) -> DQuat {
        compose_channels(&self.rotation_channels, values)
    }
}

/// `R_last * ... * R_first` over the channels (docs/math.md eq. (2)).
pub fn compose_channels(channels: &[RotationChannel], values: &[f64]) -> DQuat {
    let mut m = DQuat::IDENTITY;
    for channel in channels {
        let angle = values.get(channel.value).copied().unwrap_or(0.0);
        m = axis_rotation(channel.axis, angle) * m;
    }
    m
}

/// The rotation by `angle` radians about coordinate axis 0 = x, 1 = y, 2 = z.
pub fn axis_rotation(axis: usize, angle: f64) -> DQuat {
    match axis {
        0 => DQuat::from_rotation_x(angle),
        1 => DQuat::from_rotation_y(angle),
        _ => DQuat::from_rotation_z(angle),
    }
}

fn axis_number(axis: &Axis) -> usize {
    match axis {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
    }
}

/// The Euler rotation of an ASF `axis ax ay az ORDER` line: rotations about the fixed axes,
/// `order[0]` applied first. `XYZ` gives `Rz(az) * Ry(ay) * Rx(ax)`, not glam's
/// `EulerRot::XYZ` (docs/math.md eq. (1)). `angles` holds the angle about x, y and z.
pub fn euler_fixed_axes(angles: DVec3, order: &[Axis; 3]) -> DQuat {
    let mut c = DQuat::IDENTITY;
    for axis in order {
        let n = axis_number(axis);
        c = axis_rotation(n, angles[n]) * c;
    }
    c
}

/// Every parent index names another bone of the file.
fn check_parents(asf: &Asf) -> Result<(), RigError> {
    let n = asf.bones.len();
    for (index, bone) in asf.bones.iter().enumerate() {
        if let Some(parent) = bone.parent
            && (parent >= n || parent == index)
        {
            return Err(RigError::InvalidHierarchy {
                path: asf.path.clone(),
                bone: bone.name.clone(),
                detail: format!("parent index {parent} is not another of the {n} bones"),
            });
        }
    }
    Ok(())
}

/// The ASF bones parents before children, bonedata order when the file already has it, and
/// each ASF bone's skeleton index (the root is skeleton bone 0). Passes over the bones in file
/// order, placing each once its parent is placed; a pass that places none finds a cycle.
fn parents_first(asf: &Asf) -> Result<(Vec<usize>, Vec<Option<usize>>), RigError> {
    let n = asf.bones.len();
    let mut skeleton_index: Vec<Option<usize>> = vec![None; n];
    let mut order: Vec<usize> = Vec::with_capacity(n);
    while order.len() < n {
        let before = order.len();
        for (index, bone) in asf.bones.iter().enumerate() {
            if skeleton_index[index].is_some() {
                continue;
            }
            let parent_placed = match bone.parent {
                None => true,
                Some(parent) => skeleton_index[parent].is_some(),
            };
            if parent_placed {
                skeleton_index[index] = Some(order.len() + 1);
                order.push(index);
            }
        }
        if order.len() == before {
            let stuck = asf
                .bones
                .iter()
                .enumerate()
                .find(|(index, _)| skeleton_index[*index].is_none())
                .map(|(_, bone)| bone.name.clone())
                .unwrap_or_default();
            return Err(RigError::InvalidHierarchy {
                path: asf.path.clone(),
                bone: stuck,
                detail: "the hierarchy has a cycle: the bone is not reachable from root".into(),
            });
        }
    }
    Ok((order, skeleton_index))
}

/// The root's rotation channels and, for x, y, z, the index of its translation among the 6
/// AMC root values.
fn root_channels(asf: &Asf) -> (Vec<RotationChannel>, [Option<usize>; 3]) {
    let mut rotation = Vec::new();
    let mut translation = [None; 3];
    for (value, dof) in asf.root.order.iter().enumerate() {
        match dof {
            Dof::Tx => translation[0] = Some(value),
            Dof::Ty => translation[1] = Some(value),
            Dof::Tz => translation[2] = Some(value),
            Dof::Rx => rotation.push(RotationChannel { axis: 0, value }),
            Dof::Ry => rotation.push(RotationChannel { axis: 1, value }),
            Dof::Rz => rotation.push(RotationChannel { axis: 2, value }),
            Dof::L => {}
        }
    }
    (rotation, translation)
}

/// A bone's rotation dofs with the index of each among its AMC values.
fn rotation_channels(dofs: &[Dof]) -> Vec<RotationChannel> {
    dofs.iter()
        .enumerate()
        .filter_map(|(value, dof)| {
            let axis = match dof {
                Dof::Rx => 0,
                Dof::Ry => 1,
                Dof::Rz => 2,
                _ => return None,
            };
            Some(RotationChannel { axis, value })
        })
        .collect()
}

/// The ASF skeleton: bone 0 is the root, then the ASF bones with parents before children
/// (bonedata order whenever the file already has that property, as CMU's files do).
#[derive(Clone, Debug)]
pub struct Skeleton {
    /// The ASF the skeleton came from (for messages).
    pub path: PathBuf,
    pub name: String,
    pub bones: Vec<Bone>,
    /// The root's rest position (`:root position`).
    pub root_position: DVec3,
    /// For x, y, z: the index of the root translation among the 6 AMC root values.
    pub root_translation_channels: [Option<usize>; 3],
    /// Metres per file length unit: `0.0254 / :units length` (CMU: 0.0564444).
    pub meters_per_unit: f64,
    /// Bone indices in output order: the root, then ASF bonedata order.
    bonedata_order: Vec<usize>,
}

impl Skeleton {
    /// Builds the model from a parsed ASF (docs/math.md §1). The root's `orientation` is not
    /// used (CMU files have it zero and the ASF reader warns otherwise): `G_root = M_root`.
    pub fn from_asf(asf: &Asf) -> Result<Skeleton, RigError> {
        check_parents(asf)?;
        let (order, skeleton_index) = parents_first(asf)?;
        let (root_rotation, root_translation_channels) = root_channels(asf);

        let mut bones = Vec::with_capacity(order.len() + 1);
        bones.push(Bone {
            name: "root".to_string(),
            id: Some(0),
            asf_index: None,
            parent: None,
            children: Vec::new(),
            direction: DVec3::ZERO,
            length: 0.0,
            axis: DQuat::IDENTITY,
            rotation_channels: root_rotation,
        });
        for &index in &order {
            let asf_bone = &asf.bones[index];
            let parent = match asf_bone.parent {
                None => 0,
                Some(p) => skeleton_index[p].unwrap_or(0),
            };
            bones.push(Bone {
                name: asf_bone.name.clone(),
                id: asf_bone.id,
                asf_index: Some(index),
                parent: Some(parent),
                children: Vec::new(),
                direction: asf_bone.direction,
                length: asf_bone.length,
                axis: euler_fixed_axes(asf_bone.axis, &asf_bone.axis_order),
                rotation_channels: rotation_channels(&asf_bone.dofs),
            });
        }
        // Children in bonedata order (the order siblings are exported and matched in).
        let mut by_asf: Vec<usize> = (1..bones.len()).collect();
        by_asf.sort_by_key(|&k| bones[k].asf_index);
        for &k in &by_asf {
            if let Some(parent) = bones[k].parent {
                bones[parent].children.push(k);
            }
        }
        let mut bonedata_order = Vec::with_capacity(bones.len());
        bonedata_order.push(0);
        bonedata_order.extend(by_asf);

        let meters_per_unit = if asf.units.length > 0.0 && asf.units.length.is_finite() {
            METRES_PER_INCH / asf.units.length
        } else {
            1.0
        };
        Ok(Skeleton {
            path: asf.path.clone(),
            name: asf.name.clone(),
            bones,
            root_position: asf.root.position,
            root_translation_channels,
            meters_per_unit,
            bonedata_order,
        })
    }

    /// A skeleton of joints (`names`, `parents` with joint 0 the root and parents first, rest
    /// `positions`): bone k ends at joint k, with identity axes and no channels. Units and root
    /// channels are `like`'s, the skeleton a clip of `like` drives (docs/math.md §11.3).
    pub(crate) fn from_joints(
        like: &Skeleton,
        names: &[String],
        parents: &[Option<usize>],
        positions: &[DVec3],
    ) -> Skeleton {
        let mut bones: Vec<Bone> = (0..positions.len())
            .map(|k| {
                let parent = parents.get(k).copied().flatten().filter(|&p| p < k);
                let offset = parent.map_or(DVec3::ZERO, |p| positions[k] - positions[p]);
                Bone {
                    name: names
                        .get(k)
                        .cloned()
                        .unwrap_or_else(|| format!("joint_{k}")),
                    id: None,
                    asf_index: None,
                    parent,
                    children: Vec::new(),
                    direction: offset.normalize_or_zero(),
                    length: offset.length(),
                    axis: DQuat::IDENTITY,
                    rotation_channels: Vec::new(),
                }
            })
            .collect();
        for k in 0..bones.len() {
            if let Some(p) = bones[k].parent {
                bones[p].children.push(k);
            }
        }
        Skeleton {
            path: like.path.clone(),
            name: like.name.clone(),
            bonedata_order: (0..bones.len()).collect(),
            bones,
            root_position: positions.first().copied().unwrap_or(DVec3::ZERO),
            root_translation_channels: like.root_translation_channels,
            meters_per_unit: like.meters_per_unit,
        }
    }

    /// Number of bones, the root included (31 for CMU).
    pub fn len(&self) -> usize {
        self.bones.len()
    }

    /// Always false: a skeleton has at least its root.
    pub fn is_empty(&self) -> bool {
        self.bones.is_empty()
    }

    /// Bone index by ASF name (`root` is bone 0).
    pub fn bone_index(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|bone| bone.name == name)
    }

    /// The root, then the bones in ASF bonedata order (the order `pose` prints and
    /// `export-pinocchio` writes).
    pub fn bonedata_order(&self) -> &[usize] {
        &self.bonedata_order
    }

    /// True when `bone` is `ancestor` or lies in its subtree.
    pub fn is_in_subtree(&self, bone: usize, ancestor: usize) -> bool {
        let mut k = Some(bone);
        while let Some(b) = k {
            if b == ancestor {
                return true;
            }
            k = self.bones.get(b).and_then(|bone| bone.parent);
        }
        false
    }

    /// Rest-pose joint positions: the end point of every bone, the root at `root_position`
    /// (docs/math.md eq. (4) with all rotations identity).
    pub fn rest_joints(&self) -> Vec<DVec3> {
        let mut ends = Vec::with_capacity(self.bones.len());
        for bone in &self.bones {
            let start = match bone.parent {
                None => self.root_position,
                Some(p) => ends[p],
            };
            ends.push(start + bone.offset());
        }
        ends
    }

    /// Bone `k`'s unit rest direction: its own, or for a bone of zero length (a BVH joint with
    /// no offset to its child: the community CMU conversion's thorax and wrists) the nearest
    /// ancestor's, as if its chain went on straight (docs/math.md §4.1); `None` where no
    /// ancestor below the root has one.
    pub fn chain_direction(&self, k: usize) -> Option<DVec3> {
        let mut bone = self.bones.get(k)?;
        loop {
            let length = bone.direction.length();
            if bone.length > 0.0 && length > 0.0 && length.is_finite() {
                return Some(bone.direction / length);
            }
            bone = self.bones.get(bone.parent.filter(|&p| p > 0)?)?;
        }
    }

    /// The root's height above the lowest joint of the rest pose: `h` of the root mapping
    /// (docs/math.md eq. (11)).
    pub fn rest_root_height(&self) -> f64 {
        let joints = self.rest_joints();
        let lowest = joints.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
        self.root_position.y - lowest
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::testing::{Spec, asf, small_humanoid};
    use std::f64::consts::FRAC_PI_2;

    const EPS: f64 = 1e-12;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < EPS
    }

    #[test]
    fn axis_order_xyz_turns_about_x_first() {
        // Rx(90°) takes +y to +z, and Rz(90°) leaves +z alone. Rx applied after Rz would
        // take +y to -x instead.
        let c = euler_fixed_axes(
            DVec3::new(FRAC_PI_2, 0.0, FRAC_PI_2),
            &[Axis::X, Axis::Y, Axis::Z],
        );
        assert!(close(c * DVec3::Y, DVec3::Z), "{:?}", c * DVec3::Y);
    }

    #[test]
    fn axis_order_zyx_turns_about_z_first() {
        // Rz(90°) takes +y to -x; Rx(90°) leaves -x alone.
        let c = euler_fixed_axes(
            DVec3::new(FRAC_PI_2, 0.0, FRAC_PI_2),
            &[Axis::Z, Axis::Y, Axis::X],
        );
        assert!(close(c * DVec3::Y, -DVec3::X), "{:?}", c * DVec3::Y);
    }

    #[test]
    fn dofs_compose_in_file_order_first_token_first() {
        let asf = asf(&[
            Spec::bone("a", "root", [1.0, 0.0, 0.0]),
            Spec::bone("b", "a", [1.0, 0.0, 0.0]).dofs(&[Dof::Rz, Dof::Rx]),
        ]);
        let skeleton = Skeleton::from_asf(&asf).unwrap();
        // rx ry rz = (90°, 0, 90°): Rz * Ry * Rx takes +y to +z.
        let m = skeleton.bones[1].local_rotation(&[FRAC_PI_2, 0.0, FRAC_PI_2]);
        assert!(close(m * DVec3::Y, DVec3::Z));
        // rz rx = (90°, 90°): Rx * Rz takes +y to -x.
        let m = skeleton.bones[2].local_rotation(&[FRAC_PI_2, FRAC_PI_2]);
        assert!(close(m * DVec3::Y, -DVec3::X));
    }

    #[test]
    fn root_is_bone_zero_then_bonedata_order() {
        let skeleton = Skeleton::from_asf(&small_humanoid()).unwrap();
        assert_eq!(skeleton.len(), 11);
        assert_eq!(skeleton.bones[0].name, "root");
        assert_eq!(skeleton.bones[0].length, 0.0);
        assert_eq!(skeleton.bones[1].name, "lfemur");
        assert_eq!(skeleton.bones[2].parent, Some(1));
        assert_eq!(skeleton.bones[0].children, vec![1, 3, 5]);
        assert_eq!(
            skeleton.bonedata_order(),
            &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
        );
    }

    #[test]
    fn rest_joints_are_bone_end_points() {
        let skeleton = Skeleton::from_asf(&small_humanoid()).unwrap();
        let joints = skeleton.rest_joints();
        let femur_end = DVec3::new(0.3, -1.0, 0.0).normalize() * 4.0;
        assert!(close(joints[0], DVec3::ZERO));
        assert!(close(joints[1], femur_end));
        assert!(close(joints[2], femur_end + DVec3::new(0.0, -4.0, 0.0)));
        // h: the shin ends 4 + 4 / sqrt(1.09) below the root.
        assert!((skeleton.rest_root_height() - (4.0 + 4.0 / 1.09f64.sqrt())).abs() < EPS);
    }

    #[test]
    fn a_child_listed_before_its_parent_is_moved_after_it() {
        let asf = asf(&[
            Spec::bone("child", "parent", [0.0, 1.0, 0.0]).dofs(&[]),
            Spec::bone("parent", "root", [1.0, 0.0, 0.0])
                .length(2.0)
                .dofs(&[]),
        ]);
        let skeleton = Skeleton::from_asf(&asf).unwrap();
        assert_eq!(skeleton.bones[1].name, "parent");
        assert_eq!(skeleton.bones[2].name, "child");
        assert_eq!(skeleton.bones[2].parent, Some(1));
        assert_eq!(skeleton.bones[2].asf_index, Some(0));
        // Output order stays the file's: root, child, parent.
        assert_eq!(skeleton.bonedata_order(), &[0, 2, 1]);
        assert!(close(skeleton.rest_joints()[2], DVec3::new(2.0, 1.0, 0.0)));
    }

    #[test]
    fn a_cycle_in_the_hierarchy_is_an_error() {
        let asf = asf(&[
            Spec::bone("a", "b", [0.0, 1.0, 0.0]).dofs(&[]),
            Spec::bone("b", "a", [1.0, 0.0, 0.0]).length(2.0).dofs(&[]),
        ]);
        let error = Skeleton::from_asf(&asf).unwrap_err();
        assert!(
            matches!(error, RigError::InvalidHierarchy { .. }),
            "{error}"
        );
    }

    #[test]
    fn cmu_units_convert_to_metres_by_0_0564444() {
        // docs/formats.md, "CMU's skeletons": metres = value x (1/0.45) x 0.0254.
        let skeleton = Skeleton::from_asf(&small_humanoid()).unwrap();
        assert!((skeleton.meters_per_unit - 0.056444444).abs() < 1e-8);
    }
}
