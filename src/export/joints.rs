//! marionette's skinning matrices as a glTF joint hierarchy (docs/math.md §10).
//!
//! glTF skins a vertex with `J_k = N_k IBM_k`: the global transform of joint node k times its
//! inverse bind matrix. marionette's matrix is `S_k = T(start_k) G_k B_k T(-bind_start_k)`
//! (eq. (7) and (7a), `B_k = A_k^T` in absolute mode and I otherwise). Taking the node's global
//! transform as `N_k = T(start_k) G_k B_k` and `IBM_k = T(-bind_start_k)` makes the two equal
//! in both retarget modes; the node-local transforms then follow from FK (eq. (17)–(19)).

use glam::{DMat4, DQuat, DVec3};

use crate::rig::{LocalPose, Rig, RootPlacement};

/// The skeleton as glTF nodes: one joint node per rig bone, in bone order (parents first).
#[derive(Clone, Debug)]
pub struct JointHierarchy {
    /// The ASF bone names (`root` first).
    pub names: Vec<String>,
    pub parents: Vec<Option<usize>>,
    /// Per joint its children, in bone order.
    pub children: Vec<Vec<usize>>,
    /// The node-local translation at rest: the root's rest position for the root, and
    /// `B_p^T offset_p` for every other joint (eq. (18)), which no frame changes.
    pub translations: Vec<DVec3>,
    /// `IBM_k = T(-bind_start_k)` (eq. (17)): the inverse of the static nodes' global transform.
    pub inverse_bind: Vec<DMat4>,
    /// `C_k`, the ASF axis frame of the bone FK runs on.
    axes: Vec<DQuat>,
    /// `B_k`: `A_k^T` in absolute mode, identity otherwise.
    binds: Vec<DQuat>,
}

impl JointHierarchy {
    /// The hierarchy, rest transforms and inverse bind matrices of `rig`.
    pub fn new(rig: &Rig) -> JointHierarchy {
        let bones = &rig.skeleton().bones;
        let n = bones.len();
        let binds: Vec<DQuat> = (0..n)
            .map(|k| {
                rig.bind_rotations
                    .get(k)
                    .copied()
                    .unwrap_or(DQuat::IDENTITY)
            })
            .collect();
        let parents: Vec<Option<usize>> = bones.iter().map(|b| b.parent).collect();
        let mut children = vec![Vec::new(); n];
        for (k, parent) in parents.iter().enumerate() {
            if let Some(p) = *parent {
                children[p].push(k);
            }
        }
        let translations = parents
            .iter()
            .map(|parent| match *parent {
                Some(p) => binds[p].conjugate() * bones[p].offset(),
                None => rig.rest_root(),
            })
            .collect();
        let inverse_bind = (0..n)
            .map(|k| {
                let start = rig.bind_starts().get(k).copied().unwrap_or(DVec3::ZERO);
                DMat4::from_translation(-start)
            })
            .collect();
        JointHierarchy {
            names: bones.iter().map(|b| b.name.clone()).collect(),
            parents,
            children,
            translations,
            inverse_bind,
            axes: bones.iter().map(|b| b.axis).collect(),
            binds,
        }
    }

    /// Number of joints (the rig's bones, the root included).
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Always false: a rig has at least its root.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The node-local rotations of one frame (eq. (19)):
    /// `R_k = B_p^T C_k M_k C_k^T B_k`, and `R_root = C_0 M_0 C_0^T B_0`.
    /// Missing local rotations count as identity, as in FK.
    pub fn local_rotations(&self, local: &LocalPose, out: &mut Vec<DQuat>) {
        out.clear();
        for (k, (c, b)) in self.axes.iter().zip(&self.binds).enumerate() {
            let m = local.rotations.get(k).copied().unwrap_or(DQuat::IDENTITY);
            let turned = *c * m * c.conjugate() * *b;
            let r = match self.parents[k] {
                Some(p) => self.binds[p].conjugate() * turned,
                None => turned,
            };
            out.push(r.normalize());
        }
    }

    /// The root node's translation in one frame: the root position FK uses (eq. (11)).
    pub fn root_translation(root: &RootPlacement, local: &LocalPose) -> DVec3 {
        root.root_position(local.root_translation)
    }

    /// The joints' global transforms `N_k = N_p T(t_k) R(R_k)`, as a glTF reader computes them
    /// from the node-local rotations and the root translation of one frame.
    pub fn global_transforms(&self, rotations: &[DQuat], root_translation: DVec3) -> Vec<DMat4> {
        let mut globals: Vec<DMat4> = Vec::with_capacity(self.len());
        for k in 0..self.len() {
            let r = rotations.get(k).copied().unwrap_or(DQuat::IDENTITY);
            let local = match self.parents[k] {
                Some(_) => DMat4::from_rotation_translation(r, self.translations[k]),
                None => DMat4::from_rotation_translation(r, root_translation),
            };
            let global = match self.parents[k] {
                Some(p) => globals[p] * local,
                None => local,
            };
            globals.push(global);
        }
        globals
    }
}

#[cfg(test)]
mod tests {
    use glam::{DMat4, DQuat, DVec3};

    use super::JointHierarchy;
    use crate::rig::testing::{Spec, asf, fitted};
    use crate::rig::{JointMapping, LocalPose, Retarget, Rig, RootMotion, RootPlacement, Skeleton};

    /// root → a → b, plus c off the root; axes and fitted directions all differ from the ASF,
    /// so `A_k` and `C_k` are non-trivial in both modes.
    fn rig(retarget: Retarget) -> Rig {
        let skeleton = Skeleton::from_asf(&asf(&[
            Spec::bone("a", "root", [1.0, 0.0, 0.0])
                .length(2.0)
                .axis([0.0, 0.0, 20.0]),
            Spec::bone("b", "a", [1.0, 0.0, 0.0]).axis([10.0, 0.0, 0.0]),
            Spec::bone("c", "root", [0.0, 1.0, 0.0]).axis([0.0, 30.0, 0.0]),
        ]))
        .unwrap();
        let fitted = fitted(&[
            ([0.5, 1.0, 0.0], None),
            ([0.5, -1.0, 0.5], Some(0)),
            ([1.0, -2.0, 0.5], Some(1)),
            ([0.0, 2.0, 0.3], Some(0)),
        ]);
        Rig::adapt(&skeleton, &fitted, &JointMapping::identity(4), retarget).unwrap()
    }

    fn pose() -> LocalPose {
        LocalPose {
            frame: 1.0,
            root_translation: DVec3::new(3.0, 1.0, -2.0),
            rotations: vec![
                DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.2, 0.7),
                DQuat::from_euler(glam::EulerRot::XYZ, -0.9, 0.4, 0.1),
                DQuat::from_euler(glam::EulerRot::XYZ, 0.2, 1.1, -0.5),
                DQuat::from_euler(glam::EulerRot::XYZ, 0.6, 0.0, 0.8),
            ],
        }
    }

    fn max_difference(a: DMat4, b: DMat4) -> f64 {
        (a - b)
            .to_cols_array()
            .iter()
            .fold(0.0, |m, x| m.max(x.abs()))
    }

    #[test]
    fn joint_matrices_equal_the_skinning_matrices_in_both_modes() {
        for retarget in [Retarget::Seed, Retarget::Absolute] {
            let rig = rig(retarget);
            let joints = JointHierarchy::new(&rig);
            let local = pose();
            let root = RootPlacement::with_first_root(&rig, DVec3::ZERO, RootMotion::Full);
            let mut global = rig.new_pose();
            rig.pose(&local, &root, &mut global);
            let mut expected = vec![DMat4::IDENTITY; rig.len()];
            rig.skinning_matrices(&global, &mut expected);

            let mut rotations = Vec::new();
            joints.local_rotations(&local, &mut rotations);
            let nodes = joints
                .global_transforms(&rotations, JointHierarchy::root_translation(&root, &local));
            for k in 0..rig.len() {
                let j = nodes[k] * joints.inverse_bind[k];
                assert!(
                    max_difference(j, expected[k]) < 1e-12,
                    "{retarget:?} joint {k}: {j:?} vs {:?}",
                    expected[k]
                );
            }
        }
    }

    #[test]
    fn the_inverse_bind_matrices_invert_the_rest_nodes() {
        // At rest every node rotation is the identity, so a joint sits at the sum of the
        // translations along its chain: the fitted joint its bone starts at.
        let fitted_starts = [
            DVec3::new(0.5, 1.0, 0.0),
            DVec3::new(0.5, 1.0, 0.0),
            DVec3::new(0.5, -1.0, 0.5),
            DVec3::new(0.5, 1.0, 0.0),
        ];
        for retarget in [Retarget::Seed, Retarget::Absolute] {
            let rig = rig(retarget);
            let joints = JointHierarchy::new(&rig);
            let rest = joints.global_transforms(&[DQuat::IDENTITY; 4], joints.translations[0]);
            for k in 0..4 {
                assert!(
                    max_difference(rest[k] * joints.inverse_bind[k], DMat4::IDENTITY) < 1e-12,
                    "{retarget:?} joint {k}"
                );
                assert!((rest[k].w_axis.truncate() - fitted_starts[k]).length() < 1e-12);
            }
        }
    }
}
