//! The reduced skeleton the search embeds: the root, the branch joints and the leaves of the
//! searched joints, each the end of a chain of degree-2 joints collapsed into it
//! (docs/rigging.md, "Reduction").

use glam::DVec3;

use crate::fit::skeleton::FitSkeleton;

/// One joint of the reduced skeleton and the chain that ends at it.
#[derive(Clone, Debug)]
pub struct ReducedJoint {
    /// The [`FitSkeleton`] joint.
    pub joint: usize,
    /// The reduced parent; `None` for the root.
    pub parent: Option<usize>,
    /// The full joints from the one after the parent's down to this one (empty for the root).
    pub chain: Vec<usize>,
    /// The chain's rest length: the sum of its bones.
    pub rest_length: f64,
    /// From the parent's rest position to this one's.
    pub rest_vector: DVec3,
    /// The reduced index of the symmetric partner.
    pub mirror: Option<usize>,
    pub foot: bool,
    pub fat: bool,
    pub leaf: bool,
}

/// Reduced joints in search order: parents before children, depth first in child order.
#[derive(Clone, Debug)]
pub struct ReducedSkeleton {
    pub joints: Vec<ReducedJoint>,
}

impl ReducedSkeleton {
    /// Collapses every searched joint with exactly one searched child into the chain below it;
    /// the root is always kept.
    pub fn new(skeleton: &FitSkeleton) -> ReducedSkeleton {
        let mut joints = vec![ReducedJoint {
            joint: 0,
            parent: None,
            chain: Vec::new(),
            rest_length: 0.0,
            rest_vector: DVec3::ZERO,
            mirror: None,
            foot: skeleton.foot[0],
            fat: true,
            leaf: skeleton.searched_children(0).next().is_none(),
        }];
        // Depth first: (reduced parent, first full joint of the chain).
        let mut stack: Vec<(usize, usize)> = skeleton
            .searched_children(0)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .map(|c| (0, c))
            .collect();
        while let Some((parent, first)) = stack.pop() {
            let mut chain = vec![first];
            let mut end = first;
            loop {
                let children: Vec<usize> = skeleton.searched_children(end).collect();
                if children.len() == 1 {
                    end = children[0];
                    chain.push(end);
                } else {
                    break;
                }
            }
            let rest_length = chain.iter().map(|&j| skeleton.bone_length(j)).sum();
            let index = joints.len();
            let children: Vec<usize> = skeleton.searched_children(end).collect();
            joints.push(ReducedJoint {
                joint: end,
                parent: Some(parent),
                rest_vector: skeleton.rest[end] - skeleton.rest[joints[parent].joint],
                chain,
                rest_length,
                mirror: None,
                foot: skeleton.foot[end],
                fat: skeleton.fat[end],
                leaf: children.is_empty(),
            });
            for &c in children.iter().rev() {
                stack.push((index, c));
            }
        }
        let reduced_of = |j: usize| joints.iter().position(|r| r.joint == j);
        let mirrors: Vec<Option<usize>> = joints
            .iter()
            .map(|r| skeleton.mirror[r.joint].and_then(reduced_of))
            .collect();
        for (r, m) in joints.iter_mut().zip(mirrors) {
            r.mirror = m;
        }
        ReducedSkeleton { joints }
    }

    pub fn len(&self) -> usize {
        self.joints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The reduced children of `r`.
    pub fn children(&self, r: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.len()).filter(move |&c| self.joints[c].parent == Some(r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::skeleton::tests::stick_figure;

    #[test]
    fn the_stick_figure_reduces_to_seven_joints() {
        // Root, two toes, the chest, the head, two finger tips: the paper's 7 (its §3).
        let skeleton = FitSkeleton::from_input(&stick_figure(), None, 0.9).unwrap();
        let reduced = ReducedSkeleton::new(&skeleton);
        let names: Vec<&str> = reduced
            .joints
            .iter()
            .map(|r| skeleton.names[r.joint].as_str())
            .collect();
        assert_eq!(
            names,
            [
                "root", "ltoe", "rtoe", "chest", "head", "lfingers", "rfingers"
            ]
        );
        let chest = &reduced.joints[3];
        assert_eq!(chest.parent, Some(0));
        assert!(chest.fat && !chest.leaf);
        let lfingers = &reduced.joints[5];
        assert_eq!(lfingers.parent, Some(3));
        assert_eq!(lfingers.chain.len(), 4);
        assert_eq!(lfingers.mirror, Some(6));
        assert_eq!(reduced.joints[1].mirror, Some(2));
        assert!(reduced.joints[1].foot && reduced.joints[1].leaf);
        // The arm chain: shoulder (0, 8 → 1, 8), elbow (→ 3), wrist (→ 5), fingers (→ 5.8):
        // 1 + 2 + 2 + 0.8 = 5.8 height units.
        let unit = skeleton.scale;
        assert!((lfingers.rest_length - 5.8 * unit).abs() < 1e-12);
        assert!((lfingers.rest_vector - DVec3::new(5.8, 0.0, 0.0) * unit).length() < 1e-12);
    }

    #[test]
    fn parents_come_before_children() {
        let skeleton = FitSkeleton::from_input(&stick_figure(), None, 0.9).unwrap();
        let reduced = ReducedSkeleton::new(&skeleton);
        for (i, r) in reduced.joints.iter().enumerate().skip(1) {
            assert!(r.parent.unwrap() < i);
        }
        assert_eq!(reduced.children(3).collect::<Vec<_>>(), [4, 5, 6]);
    }
}
