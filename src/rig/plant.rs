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

/// Chains the horizontal places of the contacts (docs/math.md §11.5). Where a contact's span
/// with its blends overlaps the other foot's previous one (`c.first - p.last < 2 blend`: both
/// weigh at once), it is planted where the retarget puts its ankle relative to the other's
/// ankle, from the other's place: over the frames both are in contact, by the mean of the two
/// unplanted ankles' difference; with a gap between the contacts (the two weigh only in the
/// blends, each with the error of its nearer edge), by the ankles' difference between the
/// earlier contact's last frame and the later one's first. Both feet then have the same
/// horizontal error where both weigh, and the body's move plants both without the IK. Each
/// run of chained contacts is then moved as one, by the mean of its contacts' offsets from
/// the places of their own (the mean over each contact of the unplanted ankle), so that the
/// chain is the least-squares fit to those. `translation(i)` is the capture's root translation
/// at motion frame index `i`, `offsets[f][i]` foot `f`'s unplanted ankle relative to the root
/// and `root` the placement the offsets are measured in (any other moves a chain as one).
fn chain_places(
    contacts: &mut [Vec<Contact>; 2],
    runs: &[Vec<RangeInclusive<usize>>; 2],
    offsets: &[Vec<DVec3>; 2],
    translation: &dyn Fn(usize) -> DVec3,
    blend: f64,
    root: &RootPlacement,
) -> [Vec<DVec3>; 2] {
    let horizontal = |v: DVec3, y: f64| DVec3::new(v.x, y, v.z);
    let place = |c: &Contact| root.root_position(c.translation) + c.offset;
    let mut order: Vec<(usize, usize)> = (0..2)
        .flat_map(|f| (0..contacts[f].len()).map(move |k| (f, k)))
        .collect();
    order.sort_by(|a, b| {
        contacts[a.0][a.1]
            .first
            .total_cmp(&contacts[b.0][b.1].first)
    });
    let mut last: [Option<usize>; 2] = [None; 2];
    // The chains, as (foot, contact, offset from its own place), and each contact's chain.
    let mut chains: Vec<Vec<(usize, usize, DVec3)>> = Vec::new();
    let mut chain_of = contacts.each_ref().map(|c| vec![0; c.len()]);
    for (g, k) in order {
        let f = 1 - g;
        let own = contacts[g][k];
        let previous = last[f].filter(|&p| own.first - contacts[f][p].last < 2.0 * blend);
        last[g] = Some(k);
        let Some(p) = previous else {
            chain_of[g][k] = chains.len();
            chains.push(vec![(g, k, DVec3::ZERO)]);
            continue;
        };
        let before = contacts[f][p];
        let (start, end) = (*runs[g][k].start(), *runs[f][p].end());
        let (moved, apart) = if start <= end {
            let both = start..=end.min(*runs[g][k].end());
            let count = both.clone().count() as f64;
            let apart = both.map(|i| offsets[g][i] - offsets[f][i]).sum::<DVec3>() / count;
            (DVec3::ZERO, apart)
        } else {
            (
                translation(start) - translation(end),
                offsets[g][start] - offsets[f][end],
            )
        };
        let chained = Contact {
            translation: horizontal(before.translation + moved, own.translation.y),
            offset: horizontal(before.offset + apart, own.offset.y),
            ..own
        };
        contacts[g][k] = chained;
        chain_of[g][k] = chain_of[f][p];
        let off = horizontal(place(&chained) - place(&own), 0.0);
        chains[chain_of[f][p]].push((g, k, off));
    }
    let mut drifts = contacts.each_ref().map(|c| vec![DVec3::ZERO; c.len()]);
    for chain in chains {
        let mean = chain.iter().map(|&(_, _, off)| off).sum::<DVec3>() / chain.len() as f64;
        for (f, k, off) in chain {
            contacts[f][k].offset -= mean;
            drifts[f][k] = off - mean;
        }
    }
    drifts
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
        // the floor's both move with `origin` and `reference`; so are the drifts of
        // `chain_places`, differences of places that move with them.
        let root = RootPlacement::new(self, motion, RootMotion::Full);
        let height = |f: usize, i: usize| {
            root.root_position(motion.root_translation(i)).y + offsets[f][i].y
                - (root.floor_height() + clearance[f])
        };
        let drops = [0, 1].map(|f| {
            runs[f]
                .iter()
                .map(|run| {
                    run.clone()
                        .map(|i| height(f, i))
                        .fold(f64::NEG_INFINITY, f64::max)
                })
                .collect::<Vec<_>>()
        });
        let mut contacts = [0, 1].map(|f| {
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
        let blend = BLEND_SECONDS * source_fps;
        let drifts = chain_places(
            &mut contacts,
            &runs,
            &offsets,
            &|i| motion.root_translation(i),
            blend,
            &root,
        );
        let mut shifts: Vec<(f64, DVec3)> = (0..2)
            .flat_map(|f| {
                let (contacts, drops, drifts) = (&contacts[f], &drops[f], &drifts[f]);
                (0..contacts.len()).map(move |k| {
                    let middle = 0.5 * (contacts[k].first + contacts[k].last);
                    (middle, DVec3::new(drifts[k].x, -drops[k], drifts[k].z))
                })
            })
            .collect();
        shifts.sort_by(|a, b| a.0.total_cmp(&b.0));
        FootPlan {
            contacts,
            blend,
            runs,
            active: true,
            clearance,
            shifts,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Per foot: the contacts, their runs of frame indices and the unplanted ankles.
    type Walk = (
        [Vec<Contact>; 2],
        [Vec<RangeInclusive<usize>>; 2],
        [Vec<DVec3>; 2],
    );

    /// A made-up walk of 72 frames (AMC frame numbers equal to the indices): the root goes
    /// forward 0.01 a frame, the left foot's unplanted ankle slides back 0.012 a frame and the
    /// right one's 0.009 (a rig whose legs do not match the root's scaling), sideways apart
    /// by 0.2. Contacts: left 0..=15, right 12..=30 (both in contact over 12..=15), left
    /// 36..=40 (a gap of 6 frames, under two blends of 5), right 60..=70 (far from the rest).
    fn walk() -> Walk {
        let offsets = [(0.1, 0.3, 0.012), (-0.1, 0.5, 0.009)].map(|(x, z, back)| {
            (0..72)
                .map(|i| DVec3::new(x, 0.1 + 0.001 * i as f64, z - back * i as f64))
                .collect::<Vec<_>>()
        });
        let runs = [vec![0..=15, 36..=40], vec![12..=30, 60..=70]];
        let contacts = [0, 1].map(|f| {
            runs[f]
                .iter()
                .map(|run| {
                    let count = run.clone().count() as f64;
                    let mean =
                        |v: &dyn Fn(usize) -> DVec3| run.clone().map(v).sum::<DVec3>() / count;
                    let edge = |i: usize| Edge {
                        frame: i as f64,
                        translation: translation(i),
                        offset: offsets[f][i],
                        bottom: 0.0,
                    };
                    Contact {
                        first: *run.start() as f64,
                        last: *run.end() as f64,
                        translation: mean(&translation),
                        offset: mean(&|i| offsets[f][i]),
                        edges: [edge(*run.start()), edge(*run.end())],
                    }
                })
                .collect()
        });
        (contacts, runs, offsets)
    }

    fn translation(i: usize) -> DVec3 {
        DVec3::new(0.0, 0.9, 0.01 * i as f64)
    }

    fn placement(origin: DVec3, scale: f64) -> RootPlacement {
        RootPlacement {
            origin,
            scale,
            reference: DVec3::new(0.0, 0.9, 0.0),
            asf_position: DVec3::ZERO,
            mode: RootMotion::Full,
        }
    }

    /// The horizontal error of a foot held at `contact`'s place whose unplanted ankle is at
    /// frame `i`'s, under `root`.
    fn error(root: &RootPlacement, contact: &Contact, offsets: &[DVec3], i: usize) -> DVec3 {
        let e = root.root_position(contact.translation) + contact.offset
            - (root.root_position(translation(i)) + offsets[i]);
        DVec3::new(e.x, 0.0, e.z)
    }

    #[test]
    fn chained_feet_have_the_same_error_where_both_weigh() {
        let (mut contacts, runs, offsets) = walk();
        let own = contacts.clone();
        let plan_root = placement(DVec3::ZERO, 1.5);
        let drifts = chain_places(
            &mut contacts,
            &runs,
            &offsets,
            &translation,
            5.0,
            &plan_root,
        );
        // Under the plan's placement and under another one (moved, other scale).
        for root in [plan_root, placement(DVec3::new(3.0, 0.2, -1.0), 0.7)] {
            // Both in contact over 12..=15: the two feet's errors agree on average there.
            let apart = (12..=15)
                .map(|i| {
                    error(&root, &contacts[1][0], &offsets[1], i)
                        - error(&root, &contacts[0][0], &offsets[0], i)
                })
                .sum::<DVec3>();
            assert!(apart.length() < 1e-12, "{apart}");
            // Across the gap each blend keeps its edge's error: the right foot's at frame 30,
            // the left one's at 36; they are the same.
            let gap = error(&root, &contacts[0][1], &offsets[0], 36)
                - error(&root, &contacts[1][0], &offsets[1], 30);
            assert!(gap.length() < 1e-12, "{gap}");
        }
        // The contact 30 frames from any other keeps its own place, and no drift.
        assert_eq!(contacts[1][1], own[1][1]);
        assert_eq!(drifts[1][1], DVec3::ZERO);
        // The chain of the first three is moved so that its places lie where their own would on
        // average; the drifts are what each was moved by, across only.
        let moved = [(0, 0), (1, 0), (0, 1)].map(|(f, k)| {
            let place = |c: &Contact| plan_root.root_position(c.translation) + c.offset;
            let by = place(&contacts[f][k]) - place(&own[f][k]);
            assert!((by - drifts[f][k]).length() < 1e-12, "{f} {k}: {by}");
            assert_eq!(by.y, 0.0);
            by
        });
        let mean = moved.iter().sum::<DVec3>() / 3.0;
        assert!(mean.length() < 1e-12, "{mean}");
        // The legs make shorter steps than the root's scaling: the chain drifts, the later
        // contacts back.
        assert!(
            moved[0].z > moved[1].z && moved[1].z > moved[2].z,
            "{moved:?}"
        );
    }
}
