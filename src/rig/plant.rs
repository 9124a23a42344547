//! Foot planting for a rig driven across skeletons (docs/math.md §11.5): during each of a
//! foot's contacts, found from the capture's own ankle ([`crate::rig::contact`]), the target's
//! ankle is held at one place on the target's floor, by moving the whole body and, for what
//! that leaves when both feet are planted, by two-bone IK on the thigh and shin
//! ([`crate::rig::ik`]), blending in and out over [`BLEND_SECONDS`] around the contact.

use glam::DVec3;

use std::ops::RangeInclusive;

use crate::rig::contact::{CONTACT, FootReport, detect, lowest, measure};
use crate::rig::correspondence::{Chain, Correspondence, JointTree};
use crate::rig::fk::{CrossDrive, Rig};
use crate::rig::foot_ik::{Contact, Edge, FootPlan, Leg, foot_height, nearest};
use crate::rig::motion::Motion;
use crate::rig::retarget::{RootMotion, RootPlacement};

/// How long the IK takes to blend in before a contact and out after it.
pub const BLEND_SECONDS: f64 = 0.1;

/// `--feet`: whether a rig driven across skeletons plants its feet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Feet {
    /// Each foot follows the capture's leg directions and slides as they make it slide.
    Free,
    /// Each foot is held still on the floor while the capture's foot is planted.
    #[default]
    Plant,
}

/// The ankle of a leg chain (`chain`, root side first): the end of the last segment that runs
/// mostly downwards in the rest pose (a thigh or a shin; the foot and toes run forward). Its
/// parent is the knee and its grandparent the hip.
fn ankle_of(tree: &JointTree, chain: &[usize]) -> Option<usize> {
    chain.iter().copied().rev().find(|&j| {
        tree.parents[j].is_some_and(|p| {
            let d = tree.positions[j] - tree.positions[p];
            -d.y > DVec3::new(d.x, 0.0, d.z).length()
        })
    })
}

/// The two legs (left, right) of `target`, when each has an ankle two joints below its hip
/// and the ankle corresponds to a source joint.
pub(crate) fn legs(target: &JointTree, correspondence: &Correspondence) -> Option<[Leg; 2]> {
    let chains = target.chains();
    let leg = |side: Chain| {
        let (_, chain) = chains.iter().find(|(c, _)| *c == side)?;
        let ankle = ankle_of(target, chain)?;
        let knee = target.parents[ankle]?;
        let hip = target.parents[knee]?;
        let source_ankle = correspondence
            .source_of_target
            .get(ankle)
            .copied()
            .flatten()?;
        let in_subtree = |mut j: usize, of: usize| loop {
            if j == of {
                return true;
            }
            match target.parents[j] {
                Some(p) => j = p,
                None => return false,
            }
        };
        let below = (knee + 1..target.len())
            .filter(|&j| in_subtree(j, knee))
            .map(|j| (j, in_subtree(j, ankle)))
            .collect();
        Some(Leg {
            hip,
            knee,
            ankle,
            source_ankle,
            rest_height: target.positions[ankle].y,
            sole: Vec::new(),
            below,
        })
    };
    Some([leg(Chain::LeftLeg)?, leg(Chain::RightLeg)?])
}

impl Rig {
    /// Plans the feet of a rig driven across skeletons for `motion` at `source_fps`
    /// (docs/math.md §11.5): each foot's contacts from the capture's own ankle, and where the
    /// target's ankle is held during each: at its rest height above `rest_floor` (the rest
    /// mesh's lowest point, where the character stands; the lowest rest joint without one),
    /// on the floor [`RootPlacement::floor_height`] the ground is drawn at. With [`Feet::Free`] the contacts are only kept for
    /// [`Rig::cross_foot_report`] and [`Rig::pose`] leaves the feet where the retarget puts
    /// them; a rig of the clip's own skeleton plans nothing.
    pub fn plan_feet(
        &mut self,
        motion: &Motion,
        source_fps: f64,
        feet: Feet,
        rest_floor: Option<f64>,
    ) {
        let plan = match self.cross.as_deref() {
            Some(drive) if source_fps > 0.0 => drive.legs.as_ref().map(|legs| FootPlan {
                active: feet == Feet::Plant,
                ..self.foot_plan(drive, legs, motion, source_fps, rest_floor)
            }),
            _ => None,
        };
        if let Some(drive) = self.cross.as_mut() {
            drive.plan = plan;
        }
    }

    fn foot_plan(
        &self,
        drive: &CrossDrive,
        legs: &[Leg; 2],
        motion: &Motion,
        source_fps: f64,
        rest_floor: Option<f64>,
    ) -> FootPlan {
        let rest_floor = rest_floor.unwrap_or_else(|| lowest(&self.rest.ends));
        let clearance = legs.each_ref().map(|leg| leg.rest_height - rest_floor);
        let source = &drive.source;
        let source_leg = JointTree::from_skeleton(source.skeleton()).leg_length();
        let mut local = motion.new_local_pose();
        let (mut source_pose, mut pose) = (source.new_pose(), self.new_pose());
        let mut ankles = [Vec::new(), Vec::new()];
        let mut offsets = [Vec::new(), Vec::new()];
        let mut bottoms = [Vec::new(), Vec::new()];
        for i in 0..motion.len() {
            motion.frame(i, &mut local);
            let at = source.rest_root() + local.root_translation;
            source.pose_with_root(&local, at, &mut source_pose);
            self.cross_pose(drive, &local, DVec3::ZERO, &mut pose);
            for f in 0..2 {
                ankles[f].push(source_pose.ends[legs[f].source_ankle]);
                offsets[f].push(pose.ends[legs[f].ankle]);
                let (rotations, ends) = (&pose.rotations, &pose.ends);
                bottoms[f].push(foot_height(
                    &self.bones(),
                    &legs[f],
                    clearance[f],
                    rotations,
                    ends,
                ));
            }
        }
        let floor = lowest(&ankles[0]).min(lowest(&ankles[1]));
        let runs =
            [0, 1].map(|f| detect(&ankles[f], floor, 1.0 / source_fps, source_leg, &CONTACT));
        let numbers = motion.frame_numbers();
        // The drop is the same under any root placement of this rig: the root's height and
        // the floor's both move with `origin` and `reference`.
        let root = RootPlacement::new(self, motion, RootMotion::Full);
        let height = |f: usize, i: usize| {
            root.root_position(motion.root_translation(i)).y + offsets[f][i].y
                - (root.floor_height() + clearance[f])
        };
        let mut drops: Vec<(f64, f64)> = (0..2)
            .flat_map(|f| {
                runs[f].iter().map(move |run| {
                    let middle = 0.5 * (numbers[*run.start()] + numbers[*run.end()]) as f64;
                    let high = run
                        .clone()
                        .map(|i| height(f, i))
                        .fold(f64::NEG_INFINITY, f64::max);
                    (middle, high)
                })
            })
            .collect();
        drops.sort_by(|a, b| a.0.total_cmp(&b.0));
        let contacts = [0, 1].map(|f| {
            runs[f]
                .iter()
                .map(|run| {
                    let count = run.clone().count() as f64;
                    let mean = |v: &dyn Fn(usize) -> DVec3| {
                        run.clone().map(v).fold(DVec3::ZERO, |a, b| a + b) / count
                    };
                    Contact {
                        first: numbers[*run.start()] as f64,
                        last: numbers[*run.end()] as f64,
                        translation: mean(&|i| motion.root_translation(i)),
                        offset: mean(&|i| offsets[f][i]),
                        edges: [*run.start(), *run.end()].map(|i| Edge {
                            frame: numbers[i] as f64,
                            translation: motion.root_translation(i),
                            offset: offsets[f][i],
                            bottom: bottoms[f][i],
                        }),
                    }
                })
                .collect()
        });
        FootPlan {
            contacts,
            blend: BLEND_SECONDS * source_fps,
            runs,
            active: true,
            clearance,
            drops,
        }
    }

    /// How much foot `foot` (0 left, 1 right) is planted at AMC frame `frame`: 1 in a
    /// contact, easing to 0 over the blend before and after it, 0 elsewhere or when nothing
    /// is planned.
    pub fn planting_weight(&self, foot: usize, frame: f64) -> f64 {
        self.cross
            .as_ref()
            .and_then(|d| d.plan.as_ref())
            .and_then(|plan| nearest(plan, foot, frame))
            .map_or(0.0, |(w, _)| w)
    }

    /// Gives each leg its sole: `soles[f]` are rest mesh points (left, right) that ride with
    /// the shin below the ankle, on a rig whose ankles end their chains (no foot bone carries
    /// them). A planted foot then stands with the lowest of them on the floor, however the shin
    /// tilts it (docs/math.md §11.5). Call before [`Rig::plan_feet`].
    pub fn set_soles(&mut self, soles: [Vec<DVec3>; 2]) {
        let Some(legs) = self.cross.as_mut().and_then(|d| d.legs.as_mut()) else {
            return;
        };
        for (leg, sole) in legs.iter_mut().zip(soles) {
            let has_foot = leg.below.iter().any(|&(j, under)| under && j != leg.ankle);
            if has_foot {
                continue;
            }
            let rest_ankle = self.rest.ends[leg.ankle];
            leg.sole = sole.into_iter().map(|p| p - rest_ankle).collect();
        }
    }

    /// Whether [`Rig::pose`] plants the feet (a plan made with [`Feet::Plant`]).
    pub fn feet_planted(&self) -> bool {
        self.cross
            .as_deref()
            .and_then(|d| d.plan.as_ref())
            .is_some_and(|p| p.active)
    }

    /// The target's ankles, when the rig is driven across skeletons and has both legs.
    pub fn ankles(&self) -> Option<[usize; 2]> {
        let legs = self.cross.as_ref()?.legs.as_ref()?;
        Some([legs[0].ankle, legs[1].ankle])
    }
}

impl Rig {
    /// The feet's figures over `motion` (the clip [`Rig::plan_feet`] planned) posed with
    /// `root` (docs/math.md §11.5): the capture's contacts, the bottom of the target's feet
    /// during them (the sole's lowest point, or the ankle less its rest clearance) against the
    /// floor of `root`, the ankles' horizontal travel and the stride between their
    /// touch-downs. `None` for a rig of the clip's own skeleton or
    /// before the feet are planned.
    pub fn cross_foot_report(&self, motion: &Motion, root: &RootPlacement) -> Option<FootReport> {
        let drive = self.cross.as_deref()?;
        let (legs, plan) = (drive.legs.as_ref()?, drive.plan.as_ref()?);
        // Per frame each foot's ankle, with the height of the bottom of the foot.
        let mut paths = [Vec::new(), Vec::new()];
        let mut local = motion.new_local_pose();
        let mut pose = self.new_pose();
        for i in 0..motion.len() {
            motion.frame(i, &mut local);
            self.pose(&local, root, &mut pose);
            for (f, leg) in legs.iter().enumerate() {
                let bottom = foot_height(
                    &self.bones(),
                    leg,
                    plan.clearance[f],
                    &pose.rotations,
                    &pose.ends,
                );
                paths[f].push(pose.ends[leg.ankle].with_y(bottom));
            }
        }
        let floors = [root.floor_height(); 2];
        Some(measure(
            [&paths[0], &paths[1]],
            [&plan.runs[0], &plan.runs[1]],
            floors,
            drive.leg_length,
        ))
    }

    /// The capture's foot contacts as runs of motion frame indices (left, right), once
    /// [`Rig::plan_feet`] has run on a rig driven across skeletons.
    pub fn foot_contacts(&self) -> Option<&[Vec<RangeInclusive<usize>>; 2]> {
        Some(&self.cross.as_deref()?.plan.as_ref()?.runs)
    }
}
