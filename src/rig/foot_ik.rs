//! The per-frame part of foot planting (docs/math.md §11.5): the legs' IK chains, the clip's
//! contacts as `rig::plant` plans them, and the planting of one frame's pose: the
//! body's move that plants a foot without turning a bone, the two-bone IK for what is left, and
//! the sole. Kept apart from `plant.rs` (which plans, on
//! a `Rig`) so that forward kinematics can call it without a module cycle.

use std::ops::RangeInclusive;

use glam::{DQuat, DVec3};

use crate::rig::ik::two_bone;
use crate::rig::retarget::{RootMotion, RootPlacement};

/// What the planting needs of the rig, per bone: parent, rest offset and bind rotation.
pub(crate) struct Bones<'a> {
    pub parents: &'a [Option<usize>],
    pub offsets: &'a [DVec3],
    pub bind_rotations: &'a [DQuat],
}

/// A pose's global state (the fields of a `GlobalPose`), planted in place.
pub(crate) struct Joints<'a> {
    pub rotations: &'a mut [DQuat],
    pub starts: &'a mut [DVec3],
    pub ends: &'a mut [DVec3],
}

/// One leg of the target: the IK chain and the source joint that says when it is planted.
#[derive(Clone, Debug)]
pub(crate) struct Leg {
    pub hip: usize,
    pub knee: usize,
    pub ankle: usize,
    /// The source joint corresponding to the ankle (the capture's ankle).
    pub source_ankle: usize,
    /// The rest ankle's height (y).
    pub rest_height: f64,
    /// The sole: the rest mesh's points skinned to the shin below the ankle, relative to the
    /// rest ankle (`Rig::set_soles`); empty when no mesh was given.
    pub sole: Vec<DVec3>,
    /// The joints below the knee after it, parents first, and whether each hangs below the
    /// ankle (it keeps its global orientation) or from the knee beside it (it turns with the
    /// thigh).
    pub below: Vec<(usize, bool)>,
}

/// A contact of one foot, in AMC frame numbers, and where it holds the ankle: the mean over
/// the contact of the unplanted ankle (root-relative) and of the capture's root translation,
/// so that the plant follows any [`RootPlacement`] the pose is made with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Contact {
    pub first: f64,
    pub last: f64,
    pub translation: DVec3,
    pub offset: DVec3,
    /// The contact's first and last frames: in the blends the foot keeps the error it had
    /// there.
    pub edges: [Edge; 2],
}

/// The unplanted foot at one frame of a contact, so that its error there can be found under
/// any [`RootPlacement`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Edge {
    /// The AMC frame number.
    pub frame: f64,
    /// The capture's root translation.
    pub translation: DVec3,
    /// The ankle, root-relative.
    pub offset: DVec3,
    /// The bottom of the foot ([`foot_height`]), root-relative.
    pub bottom: f64,
}

/// The contacts of both legs over one clip.
#[derive(Clone, Debug)]
pub(crate) struct FootPlan {
    pub contacts: [Vec<Contact>; 2],
    /// `plant::BLEND_SECONDS` in AMC frames.
    pub blend: f64,
    /// The contacts as runs of motion frame indices (for the foot report).
    pub runs: [Vec<RangeInclusive<usize>>; 2],
    /// Whether the feet are planted (`--feet plant`) or only measured (`--feet free`).
    pub active: bool,
    /// Per leg, how high above the floor its ankle is planted: the rest ankle's height above
    /// the rest pose's floor.
    pub clearance: [f64; 2],
    /// How far the whole body moves (AMC frame number, shift), one entry per contact at its
    /// middle, in time order. Down by the drop: the unplanted ankle's greatest height above
    /// the target's floor during the contact (a capture's floor is seldom level with its y = 0
    /// over a whole clip; interpolated between the contacts, this takes the difference out
    /// where no foot is planted). Across by the contact's drift: its place less the mean of
    /// the unplanted ankle over it, where `plant::chain_places` chained it (so that the
    /// body carries the chain's drift between contacts too). The body's move of `plant`
    /// settles each planted foot from there.
    pub shifts: Vec<(f64, DVec3)>,
}

/// The contact of `foot` nearest to `frame` that weighs on it, and its weight.
pub(crate) fn nearest(plan: &FootPlan, foot: usize, frame: f64) -> Option<(f64, &Contact)> {
    let smooth = |t: f64| {
        let t = t.clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    if !plan.active {
        return None;
    }
    plan.contacts
        .get(foot)?
        .iter()
        .map(|c| {
            let outside = (c.first - frame).max(frame - c.last).max(0.0);
            let w = if plan.blend > 0.0 {
                smooth(1.0 - outside / plan.blend)
            } else if outside == 0.0 {
                1.0
            } else {
                0.0
            };
            (w, c)
        })
        .filter(|(w, _)| *w > 0.0)
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// The body's shift at AMC frame `frame`: linear between the contacts' middles, the first's
/// before it and the last's after it, none without contacts; with `--root-motion in-place`
/// only its height (the feet are held only vertically).
fn shift_at(plan: &FootPlan, root: &RootPlacement, frame: f64) -> DVec3 {
    let shifts = &plan.shifts;
    let after = shifts.partition_point(|&(at, _)| at <= frame);
    let by = match (after.checked_sub(1).map(|i| shifts[i]), shifts.get(after)) {
        (Some((a, da)), Some(&(b, db))) if b > a => da + (db - da) * (frame - a) / (b - a),
        (Some((_, d)), _) | (None, Some(&(_, d))) => d,
        (None, None) => DVec3::ZERO,
    };
    match root.mode {
        RootMotion::Full => by,
        RootMotion::InPlace => DVec3::new(0.0, by.y, 0.0),
    }
}

/// Plants the legs of `pose` (the state of an unplanted pose of a rig driven across skeletons at AMC frame
/// `frame`) by `plan`: each ankle goes to its contact's place, blended by the weight, on the
/// floor of `root` raised by the ankle's clearance; with `--root-motion in-place` the
/// ankle keeps its horizontal place and is only held on the floor. The body moves first, by
/// [`body_offset`], so that a foot planted alone lands on its place with every bone keeping
/// its direction, and in double support rises by [`level`]'s share and then moves to where
/// the legs turn least ([`settle`]); only what is left when both feet weigh goes to the
/// two-bone IK.
pub(crate) fn plant(
    bones: &Bones,
    legs: &[Leg; 2],
    plan: &FootPlan,
    frame: f64,
    root: &RootPlacement,
    mut pose: Joints,
) {
    if !plan.active {
        return;
    }
    // The body comes down by the capture's floor drift between contacts and carries the
    // chained places' drift; each planted foot's error is then where its ankle is held less
    // where it is.
    shift(&mut pose, shift_at(plan, root, frame));
    let held = [0, 1].map(|f| {
        let (w, contact) = nearest(plan, f, frame)?;
        let clearance = plan.clearance[f];
        let place = held_place(bones, &legs[f], clearance, contact, root, &pose);
        let mut error = place - pose.ends[legs[f].ankle];
        // In a blend the goal keeps the error of the contact's nearer edge, so that a foot
        // landing or lifting moves as the capture's does, only shifted, rather than being
        // pulled back towards its place as the capture's foot swings away.
        let edge = if frame < contact.first {
            Some(&contact.edges[0])
        } else if frame > contact.last {
            Some(&contact.edges[1])
        } else {
            None
        };
        if let Some(edge) = edge {
            let at = root.root_position(edge.translation) + shift_at(plan, root, edge.frame);
            let bottom = at.y + edge.bottom;
            error.y = root.floor_height() - bottom;
            if root.mode != RootMotion::InPlace {
                let then = place - (at + edge.offset);
                error = DVec3::new(then.x, error.y, then.z);
            }
        }
        Some((w, error))
    });
    let mut body = body_offset(held.map(|h| h.unwrap_or((0.0, DVec3::ZERO))));
    if let [Some((w0, e0)), Some((w1, e1))] = held {
        // Where both weigh, the body rises from the lower need towards the higher as far as
        // that bends the legs less, by the share both weights give (continuous again).
        let joints = (&*pose.rotations, &*pose.ends);
        body.y += w0 * w1 * (level(bones, legs, joints, [e0, e1], body) - e0.y.min(e1.y));
    }
    // Each weighing foot's goal blends from where that move takes the ankle (weight 0: a
    // swinging foot rides with the body) to its place (weight 1).
    let goals = [0, 1].map(|f| {
        held[f].map(|(w, error)| (w, pose.ends[legs[f].ankle] + body + w * (error - body)))
    });
    let (body, goals, slack) = settle(bones, legs, &pose, goals, body);
    shift(&mut pose, body);
    for (f, leg) in legs.iter().enumerate() {
        let Some((w, goal)) = goals[f] else {
            continue;
        };
        // The IK takes what the body's move left.
        let ankle = pose.ends[leg.ankle];
        if (goal - ankle).length_squared() <= RESIDUAL * RESIDUAL {
            continue;
        }
        let solved = held_in_turn(bones, leg, &pose, (ankle, goal, slack[f]), w);
        apply(bones, leg, &solved, &mut pose);
    }
}

/// Per foot, where it weighs, its weight and the goal of its ankle.
type Goals = [Option<(f64, DVec3)>; 2];

/// The body's move, and each foot's goal, that reach the feet's `goals` (weight, goal of the
/// ankle, where the pose is not yet moved) with the least bend (docs/math.md §11.5). One foot
/// alone: the move takes its ankle onto its goal, so that no bone turns. Two: the move from
/// `start` that makes the larger of the two legs' IK turns smallest (a foot's turn times its
/// weight over [`FULL_WEIGHT`] while that is under 1), each foot free to stand up to
/// [`FOOT_SLACK`] of the leg above or below its goal where that keeps the turns within
/// [`PLANTED_TURN_DEGREES`] (and otherwise to bend less); a simplex search, with a goal out of
/// a leg's reach counting far more than any turn. The weights keep it continuous: as one
/// foot's weight goes to 0 the move goes to the other's own. Also what is left of each foot's
/// slack.
fn settle(
    bones: &Bones,
    legs: &[Leg; 2],
    pose: &Joints,
    goals: Goals,
    start: DVec3,
) -> (DVec3, Goals, [f64; 2]) {
    let (rotations, ends) = (&*pose.rotations, &*pose.ends);
    let reach = |leg: &Leg| leg.reach(ends);
    let slack = [0, 1].map(|f| FOOT_SLACK * reach(&legs[f]));
    let (w0, g0, w1, g1) = match goals {
        [Some((_, g)), None] => return (g - ends[legs[0].ankle], goals, slack),
        [None, Some((_, g))] => return (g - ends[legs[1].ankle], goals, slack),
        [None, None] => return (start, goals, slack),
        [Some((w0, g0)), Some((w1, g1))] => (w0, g0, w1, g1),
    };
    let cap = PLANTED_TURN_DEGREES.to_radians();
    let scale = reach(&legs[0]);
    // x: the body's move, then the two feet's rises in slacks.
    let feet = |x: &[f64; 5]| {
        [(0, w0, g0), (1, w1, g1)]
            .map(|(f, w, g)| (f, w, g + DVec3::Y * (x[3 + f].clamp(-1.0, 1.0) * slack[f])))
    };
    let cost = |x: &[f64; 5]| {
        let o = DVec3::new(x[0], x[1], x[2]);
        let mut worst: f64 = 0.0;
        let mut out = 0.0;
        for (f, w, g) in feet(x) {
            let leg = &legs[f];
            let goal = g - o;
            out += ((goal - ends[leg.hip]).length() / reach(leg) - 1.0).max(0.0)
                + (x[3 + f].abs() - 1.0).max(0.0);
            let turn = solve(bones, leg, rotations, ends, goal, w).turn();
            worst = worst.max((w / FULL_WEIGHT).min(1.0) * turn);
        }
        // Within the limit, the feet as near their goals as can be; beyond it, the least turn.
        let moved = (o - start).length() / scale;
        worst.max(cap)
            + SLACK_COST * (x[3].abs() + x[4].abs())
            + MOVE_COST * moved
            + OUT_OF_REACH * out
    };
    // A simplex can stall where the larger turn changes leg: restarted from where it stopped
    // until a restart gains nothing.
    let steps = [0.02 * scale, 0.02 * scale, 0.02 * scale, 0.5, 0.5];
    let mut x = [start.x, start.y, start.z, 0.0, 0.0];
    for _ in 0..RESTARTS {
        let next = nelder_mead(&cost, x, steps, 1e-9);
        let gain = cost(&x) - cost(&next);
        x = next;
        if gain <= 1e-12 {
            break;
        }
    }
    let held = feet(&x).map(|(_, w, g)| Some((w, g)));
    // What is left of each foot's slack for the IK's own limit (`held_in_turn`).
    let left = [0, 1].map(|f| slack[f] * (1.0 - x[3 + f].abs().min(1.0)));
    (DVec3::new(x[0], x[1], x[2]), held, left)
}

/// What using a foot's whole slack costs in [`settle`] (radians): little against a degree, so
/// that it is used wherever it lowers a turn above the limit, and otherwise not at all.
const SLACK_COST: f64 = 1e-4;

/// What moving the body from where [`settle`] starts costs, per leg length (radians): little
/// against a degree, so that of the moves that turn the legs alike the nearest is taken and
/// the body moves on smoothly from frame to frame.
const MOVE_COST: f64 = 0.01;

/// How much a goal out of a leg's reach costs in [`settle`], per leg length beyond it
/// (radians): far more than any turn.
const OUT_OF_REACH: f64 = 1000.0;

/// The point near `start` where `cost` is least, by a Nelder–Mead simplex of first sizes
/// `steps`, until the simplex spans less than `tolerance` of them (or 1000 rounds). Never
/// worse than `start`.
fn nelder_mead<const N: usize>(
    cost: &dyn Fn(&[f64; N]) -> f64,
    start: [f64; N],
    steps: [f64; N],
    tolerance: f64,
) -> [f64; N] {
    let mut simplex: Vec<([f64; N], f64)> = (0..=N)
        .map(|k| {
            let mut p = start;
            if k > 0 {
                p[k - 1] += steps[k - 1];
            }
            (p, cost(&p))
        })
        .collect();
    let along = |from: &[f64; N], to: &[f64; N], t: f64| {
        std::array::from_fn(|i| from[i] + t * (to[i] - from[i]))
    };
    for _ in 0..1000 {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let size = simplex[1..]
            .iter()
            .flat_map(|(p, _)| (0..N).map(|i| (p[i] - simplex[0].0[i]).abs() / steps[i]))
            .fold(0.0, f64::max);
        if size < tolerance {
            break;
        }
        let centroid: [f64; N] =
            std::array::from_fn(|i| simplex[..N].iter().map(|(p, _)| p[i]).sum::<f64>() / N as f64);
        let (worst, worst_cost) = simplex[N];
        let at = |t: f64| {
            let p = along(&centroid, &worst, t);
            (p, cost(&p))
        };
        let reflected = at(-1.0);
        if reflected.1 < simplex[0].1 {
            let expanded = at(-2.0);
            simplex[N] = if expanded.1 < reflected.1 {
                expanded
            } else {
                reflected
            };
        } else if reflected.1 < simplex[N - 1].1 {
            simplex[N] = reflected;
        } else {
            let contracted = if reflected.1 < worst_cost {
                at(-0.5)
            } else {
                at(0.5)
            };
            if contracted.1 < worst_cost.min(reflected.1) {
                simplex[N] = contracted;
            } else {
                let best = simplex[0].0;
                for v in simplex.iter_mut().skip(1) {
                    let p = along(&best, &v.0, 0.5);
                    *v = (p, cost(&p));
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    if simplex[0].1 < cost(&start) {
        simplex[0].0
    } else {
        start
    }
}

/// The most a planted thigh or shin turns from the capture's direction while its foot can stay
/// within [`FOOT_SLACK`] of its goal (docs/math.md §11.5): half a degree under issue 24's 5°,
/// for what the sole's rounds and the levelled body add.
const PLANTED_TURN_DEGREES: f64 = 4.5;

/// How far a planted ankle may stay from its goal, as a fraction of the leg's thigh and shin,
/// so that its thigh and shin turn no more than [`PLANTED_TURN_DEGREES`]: 8 mm on a leg of
/// 80 cm, half the 2 % of the leg the feet's height is held to (the other half for the sole's
/// rounds). [`settle`] spends it first, in height; [`held_in_turn`] what is left.
const FOOT_SLACK: f64 = 0.01;

/// In [`settle`], a foot's turn counts in full from this weight on, and by its weight over
/// this below it (so that the body's move stays continuous as a foot's weight goes to 0).
const FULL_WEIGHT: f64 = 0.25;

/// How many times [`settle`]'s simplex search starts again from where it stopped.
const RESTARTS: usize = 10;

/// `leg` solved towards `goal` from its `ankle`: all the way where that turns its thigh and
/// shin at most [`PLANTED_TURN_DEGREES`]; otherwise as far along as keeps that turn, but never
/// stopping farther than `slack` short of the goal, and never turning more than at the goal.
fn held_in_turn(
    bones: &Bones,
    leg: &Leg,
    pose: &Joints,
    (ankle, goal, slack): (DVec3, DVec3, f64),
    w: f64,
) -> Bend {
    let at = |t: f64| {
        solve(
            bones,
            leg,
            pose.rotations,
            pose.ends,
            ankle + t * (goal - ankle),
            w,
        )
    };
    let cap = PLANTED_TURN_DEGREES.to_radians();
    let full = at(1.0);
    if full.turn() <= cap {
        return full;
    }
    // The least fraction of the way that leaves the ankle within the slack of its goal (0 or
    // less where the goal lies within it).
    let nearest = 1.0 - slack / (goal - ankle).length();
    let (mut within, mut beyond) = (0.0, 1.0);
    for _ in 0..30 {
        let mid = 0.5 * (within + beyond);
        if at(mid).turn() <= cap {
            within = mid;
        } else {
            beyond = mid;
        }
    }
    // The line from the ankle to the goal may pass where the leg turns more than at the goal
    // (a leg the body's move turned as a whole, nearly straight): never worse than the goal.
    let held = at(within.max(nearest));
    if held.turn() <= full.turn() {
        held
    } else {
        full
    }
}

/// Solves `leg` for its ankle at `goal` (the IK of [`bend`]); with a sole the ankle's height
/// depends on the shin's turn, and the turn on the height a little: three rounds settle it,
/// the goal rising by `w` times what the turn lowers the sole's lowest point.
fn solve(
    bones: &Bones,
    leg: &Leg,
    rotations: &[DQuat],
    ends: &[DVec3],
    goal: DVec3,
    w: f64,
) -> Bend {
    let mut solved = bend(leg, ends, goal);
    if !leg.sole.is_empty() {
        let sole = |shin: DQuat| lowest_sole(leg, shin * bones.bind_rotations[leg.ankle]);
        let unturned = sole(rotations[leg.ankle]);
        for _ in 0..3 {
            let turned = sole(solved.shin * rotations[leg.ankle]);
            solved = bend(leg, ends, goal + w * DVec3::Y * (unturned - turned));
        }
    }
    solved
}

/// How far a goal may lie from the ankle before the IK is solved for it: below this the leg
/// keeps the capture's directions exactly.
const RESIDUAL: f64 = 1e-12;

/// Moves every joint of `pose` by `by`: no bone's direction changes.
fn shift(pose: &mut Joints, by: DVec3) {
    if by != DVec3::ZERO {
        for p in pose.starts.iter_mut().chain(pose.ends.iter_mut()) {
            *p += by;
        }
    }
}

/// Where `leg`'s ankle is held during `contact` (docs/math.md §11.5): horizontally at the
/// contact's place (with `--root-motion in-place` where the ankle is), vertically at its
/// `clearance` above the floor, or with a sole so high that the sole's lowest point, turned
/// with the shin as the pose has it, touches the floor.
fn held_place(
    bones: &Bones,
    leg: &Leg,
    clearance: f64,
    contact: &Contact,
    root: &RootPlacement,
    pose: &Joints,
) -> DVec3 {
    let ankle = pose.ends[leg.ankle];
    let mut place = root.root_position(contact.translation) + contact.offset;
    if root.mode == RootMotion::InPlace {
        place = DVec3::new(ankle.x, place.y, ankle.z);
    }
    let floor = root.floor_height();
    place.y = if leg.sole.is_empty() {
        floor + clearance
    } else {
        floor
            - lowest_sole(
                leg,
                pose.rotations[leg.ankle] * bones.bind_rotations[leg.ankle],
            )
    };
    place
}

/// How far the whole body moves when the feet, each with its planting weight and error
/// `(w, e)`, are planted (docs/math.md §11.5). One foot alone (the other's weight 0) moves it
/// by `w e`: at full weight the foot lands on its place and no bone turns. When both weigh, it
/// goes horizontally by `(w0 + w1 - w0 w1) (w0 e0 + w1 e1) / (w0 + w1)`: halfway between the
/// two corrections in double support (the smallest the larger of the two legs' IK can be), and
/// by the whole of an error the two feet share (chained places) whenever one weighs 1, so
/// that neither leg bends; and by `w0 e0 + w1 e1 - w0 w1 max(e0, e1)` in y, the lower of the
/// two (the foot that has further to come down reaches without the leg stretching; the other
/// rises by bending; `plant` then raises the body where that bends the legs less). Both are
/// continuous in the weights, so nothing pops as a contact blends in or out.
pub(crate) fn body_offset(feet: [(f64, DVec3); 2]) -> DVec3 {
    let [(w0, e0), (w1, e1)] = feet;
    let sum = w0 + w1;
    if sum <= 0.0 {
        return DVec3::ZERO;
    }
    let across = (sum - w0 * w1) * (w0 * e0 + w1 * e1) / sum;
    let y = w0 * e0.y + w1 * e1.y - w0 * w1 * e0.y.max(e1.y);
    DVec3::new(across.x, y, across.z)
}

/// The body's height in double support (docs/math.md §11.5): with both feet at full weight,
/// errors `errors` and the body across at `body`, the move in y between the lower and the
/// higher need (the feet's `e.y`) that turns the more-turned of the two legs' thighs and shins
/// least. At the lower need the leg with the higher one bends by the whole difference; rising,
/// that leg bends less and the other stretches, as far as it reaches (its goal within its two
/// bones' length, so the foot still lands).
fn level(
    bones: &Bones,
    legs: &[Leg; 2],
    (rotations, ends): (&[DQuat], &[DVec3]),
    errors: [DVec3; 2],
    body: DVec3,
) -> f64 {
    let (low, high) = if errors[0].y <= errors[1].y {
        (0, 1)
    } else {
        (1, 0)
    };
    let turn = |f: usize, y: f64| {
        let leg = &legs[f];
        let goal = ends[leg.ankle] + errors[f] - DVec3::new(body.x, y, body.z);
        if (goal - ends[leg.hip]).length() > leg.reach(ends) {
            return f64::INFINITY;
        }
        solve(bones, leg, rotations, ends, goal, 1.0).turn()
    };
    let (mut lo, mut hi) = (errors[low].y, errors[high].y);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if turn(low, mid) < turn(high, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The IK of one leg: the thigh's and shin's turns and where the knee and the ankle go.
struct Bend {
    thigh: DQuat,
    shin: DQuat,
    knee: DVec3,
    ankle: DVec3,
}

impl Bend {
    /// The larger of the thigh's and the shin's turns (radians): what the planting's limits
    /// hold (docs/math.md §11.5).
    fn turn(&self) -> f64 {
        let shin = self.shin.angle_between(DQuat::IDENTITY);
        self.thigh.angle_between(DQuat::IDENTITY).max(shin)
    }
}

impl Leg {
    /// The thigh's and the shin's lengths together in a pose's joint positions `ends`.
    fn reach(&self, ends: &[DVec3]) -> f64 {
        (ends[self.knee] - ends[self.hip]).length() + (ends[self.ankle] - ends[self.knee]).length()
    }
}

/// Solves `leg` of `pose` for its ankle at `goal` (docs/math.md §11.5).
fn bend(leg: &Leg, ends: &[DVec3], goal: DVec3) -> Bend {
    let (hip, knee, ankle) = (ends[leg.hip], ends[leg.knee], ends[leg.ankle]);
    let solved = two_bone(hip, knee, ankle, goal);
    let arc = |from: DVec3, to: DVec3| match (from.try_normalize(), to.try_normalize()) {
        (Some(a), Some(b)) => DQuat::from_rotation_arc(a, b),
        _ => DQuat::IDENTITY,
    };
    let thigh = arc(knee - hip, solved.knee - hip);
    Bend {
        thigh,
        shin: arc(thigh * (ankle - knee), solved.ankle - solved.knee) * thigh,
        knee: solved.knee,
        ankle: solved.ankle,
    }
}

/// Writes a solved leg into `pose`: the thigh and shin turn, the joints below the ankle keep
/// their global orientation and move with it, other joints below the knee turn with the thigh.
fn apply(bones: &Bones, leg: &Leg, bend: &Bend, pose: &mut Joints) {
    pose.rotations[leg.knee] = (bend.thigh * pose.rotations[leg.knee]).normalize();
    pose.ends[leg.knee] = bend.knee;
    pose.rotations[leg.ankle] = (bend.shin * pose.rotations[leg.ankle]).normalize();
    pose.starts[leg.ankle] = bend.knee;
    pose.ends[leg.ankle] = bend.ankle;
    for &(j, under_ankle) in &leg.below {
        let Some(p) = bones.parents[j].filter(|_| j != leg.ankle) else {
            continue;
        };
        if !under_ankle {
            pose.rotations[j] = (bend.thigh * pose.rotations[j]).normalize();
        }
        pose.starts[j] = pose.ends[p];
        pose.ends[j] = pose.starts[j] + pose.rotations[j] * bones.offsets[j];
    }
}

/// The lowest point of `leg`'s sole relative to its ankle (negative: below it) when the shin's
/// skinning rotation is `turn`.
fn lowest_sole(leg: &Leg, turn: DQuat) -> f64 {
    leg.sole
        .iter()
        .map(|p| (turn * *p).y)
        .fold(f64::INFINITY, f64::min)
}

/// The height of the bottom of `leg`'s foot in a pose (its `rotations` and joint positions
/// `ends`): its sole's lowest point, or without a sole the ankle less its `clearance`.
pub(crate) fn foot_height(
    bones: &Bones,
    leg: &Leg,
    clearance: f64,
    rotations: &[DQuat],
    ends: &[DVec3],
) -> f64 {
    let ankle = ends[leg.ankle].y;
    if leg.sole.is_empty() {
        ankle - clearance
    } else {
        let turn = rotations[leg.ankle] * bones.bind_rotations[leg.ankle];
        ankle + lowest_sole(leg, turn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A made-up pair of legs, hip, knee and ankle each, below a pelvis at (0, 1, 0), bones
    /// at rest (identity rotations), and a plan with one contact of the left foot over AMC
    /// frames 10 to 20 that holds its ankle at (0.13, 0.1, 0.02), 0.1 above the floor y = 0;
    /// unplanted, that ankle stands at (0.1, 0.12, 0), and it stood 0.05 further back in z at
    /// the contact's last frame (as a capture's foot that slid).
    struct Walk {
        parents: Vec<Option<usize>>,
        offsets: Vec<DVec3>,
        binds: Vec<DQuat>,
        legs: [Leg; 2],
        plan: FootPlan,
        root: RootPlacement,
    }

    const POINTS: [DVec3; 7] = [
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.1, 1.0, 0.0),
        DVec3::new(0.1, 0.56, 0.08),
        DVec3::new(0.1, 0.12, 0.0),
        DVec3::new(-0.1, 1.0, 0.0),
        DVec3::new(-0.1, 0.56, 0.08),
        DVec3::new(-0.1, 0.12, 0.0),
    ];

    fn walk() -> Walk {
        let parents = vec![None, Some(0), Some(1), Some(2), Some(0), Some(4), Some(5)];
        let offsets = (0..7)
            .map(|j| parents[j].map_or(DVec3::ZERO, |p: usize| POINTS[j] - POINTS[p]))
            .collect();
        let leg = |hip: usize| Leg {
            hip,
            knee: hip + 1,
            ankle: hip + 2,
            source_ankle: hip + 2,
            rest_height: 0.1,
            sole: Vec::new(),
            below: vec![(hip + 2, true)],
        };
        let edge = |frame: f64, back: f64| Edge {
            frame,
            translation: DVec3::ZERO,
            offset: POINTS[3] - DVec3::new(0.0, 0.0, back),
            bottom: POINTS[3].y - 0.1,
        };
        let contact = Contact {
            first: 10.0,
            last: 20.0,
            translation: DVec3::ZERO,
            offset: DVec3::new(0.13, 0.1, 0.02),
            edges: [edge(10.0, 0.0), edge(20.0, 0.05)],
        };
        Walk {
            parents,
            offsets,
            binds: vec![DQuat::IDENTITY; 7],
            legs: [leg(1), leg(4)],
            plan: FootPlan {
                contacts: [vec![contact], Vec::new()],
                blend: 5.0,
                runs: [vec![10..=20], Vec::new()],
                active: true,
                clearance: [0.1, 0.1],
                shifts: Vec::new(),
            },
            root: RootPlacement {
                origin: DVec3::ZERO,
                scale: 1.0,
                reference: DVec3::ZERO,
                asf_position: DVec3::ZERO,
                mode: RootMotion::Full,
            },
        }
    }

    /// The made-up walk planted at `frame`: rotations, starts and ends.
    fn planted(frame: f64) -> (Vec<DQuat>, Vec<DVec3>, Vec<DVec3>) {
        let w = walk();
        let mut rotations = vec![DQuat::IDENTITY; 7];
        let mut starts: Vec<DVec3> = (0..7)
            .map(|j| w.parents[j].map_or(POINTS[j], |p| POINTS[p]))
            .collect();
        let mut ends = POINTS.to_vec();
        let bones = Bones {
            parents: &w.parents,
            offsets: &w.offsets,
            bind_rotations: &w.binds,
        };
        let joints = Joints {
            rotations: &mut rotations,
            starts: &mut starts,
            ends: &mut ends,
        };
        plant(&bones, &w.legs, &w.plan, frame, &w.root, joints);
        (rotations, starts, ends)
    }

    #[test]
    fn a_foot_planted_alone_is_reached_by_moving_the_body() {
        let (rotations, starts, ends) = planted(15.0);
        // The ankle on its place; every joint moved by the same (0.03, -0.02, 0.02).
        assert!(
            (ends[3] - DVec3::new(0.13, 0.1, 0.02)).length() < 1e-12,
            "{}",
            ends[3]
        );
        for j in 0..7 {
            assert!((ends[j] - POINTS[j] - DVec3::new(0.03, -0.02, 0.02)).length() < 1e-12);
            assert!(
                (ends[j] - starts[j] - walk().offsets[j]).length() < 1e-12,
                "bone {j}"
            );
            assert!(rotations[j].abs_diff_eq(DQuat::IDENTITY, 1e-12), "bone {j}");
        }
    }

    #[test]
    fn in_a_blend_a_foot_planted_alone_moves_the_body_by_its_blended_error() {
        // Two frames after the contact, 3/5 of the blend is left: w = smoothstep(0.6).
        let w = 0.6 * 0.6 * (3.0 - 2.0 * 0.6);
        // The error at the last frame: (0.13 - 0.1, 0 - 0.02, 0.02 - (-0.05)).
        let error = DVec3::new(0.03, -0.02, 0.07);
        let (rotations, starts, ends) = planted(22.0);
        // The foot's goal: where the body's blended move w e takes the ankle, and w (e - w e)
        // more towards its place. Alone, the foot is taken there by the body, the whole of
        // w (2 - w) e: every joint moves by it and no bone turns.
        let by = w * (2.0 - w) * error;
        for j in 0..7 {
            assert!(
                (ends[j] - POINTS[j] - by).length() < 1e-12,
                "joint {j}: {}",
                ends[j]
            );
            assert!(
                (ends[j] - starts[j] - walk().offsets[j]).length() < 1e-12,
                "bone {j}"
            );
            assert!(rotations[j].abs_diff_eq(DQuat::IDENTITY, 1e-12), "bone {j}");
        }
    }

    /// The walk's bones at rest with their joints at `ends`: starts, rotations and offsets.
    fn at_rest(w: &Walk, ends: &[DVec3]) -> (Vec<DVec3>, Vec<DQuat>, Vec<DVec3>) {
        let starts: Vec<DVec3> = (0..7)
            .map(|j| w.parents[j].map_or(ends[j], |p: usize| ends[p]))
            .collect();
        let offsets = (0..7).map(|j| ends[j] - starts[j]).collect();
        (starts, vec![DQuat::IDENTITY; 7], offsets)
    }

    /// The larger of the two legs' IK turns (degrees) with the body moved by `body` and the
    /// ankles of `ends` sent to `goals` (where the pose is not yet moved).
    fn larger_turn(legs: &[Leg; 2], ends: &[DVec3], goals: [DVec3; 2], body: DVec3) -> f64 {
        let moved: Vec<DVec3> = ends.iter().map(|&p| p + body).collect();
        (0..2)
            .map(|f| {
                let b = bend(&legs[f], &moved, goals[f]);
                let angle = |q: DQuat| q.angle_between(DQuat::IDENTITY).to_degrees();
                angle(b.thigh).max(angle(b.shin))
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn in_double_support_the_body_moves_where_the_legs_turn_least() {
        // The walk's legs in stride: the left turned 20° forward about its hip, the right 20°
        // back; the rear foot must stand 0.03 higher than the capture has it (a sole tilted
        // toe-down), the front one where it is, both at full weight.
        let w = walk();
        let mut ends = POINTS.to_vec();
        for (hip, angle) in [(1, 20f64), (4, -20.0)] {
            let turn = DQuat::from_rotation_x(-angle.to_radians());
            for j in hip + 1..hip + 3 {
                ends[j] = POINTS[hip] + turn * (POINTS[j] - POINTS[hip]);
            }
        }
        let (mut starts, mut rotations, offsets) = at_rest(&w, &ends);
        let bones = Bones {
            parents: &w.parents,
            offsets: &offsets,
            bind_rotations: &w.binds,
        };
        let goals = [ends[3], ends[6] + DVec3::new(0.0, 0.03, 0.0)];
        let rest = ends.clone();
        // Where the move of `body_offset` and `level` puts the body: the lower need, raised as
        // far as the front leg reaches.
        let errors = [DVec3::ZERO, goals[1] - ends[6]];
        let mut start = body_offset([(1.0, errors[0]), (1.0, errors[1])]);
        start.y = level(&bones, &w.legs, (&rotations, &ends), errors, start);
        let pose = Joints {
            rotations: &mut rotations,
            starts: &mut starts,
            ends: &mut ends,
        };
        let (body, held, _) = settle(
            &bones,
            &w.legs,
            &pose,
            [Some((1.0, goals[0])), Some((1.0, goals[1]))],
            start,
        );
        let held = held.map(|h| h.unwrap().1);
        // Each foot within its slack of its goal, in height only.
        let leg = (POINTS[2] - POINTS[1]).length() + (POINTS[3] - POINTS[2]).length();
        for f in 0..2 {
            let off = held[f] - goals[f];
            assert!(off.x == 0.0 && off.z == 0.0, "{off}");
            assert!(off.y.abs() <= FOOT_SLACK * leg + 1e-12, "{off}");
        }
        // The turn at the start is over issue 24's 5°; moved, both legs turn as a whole more
        // than they bend, within the limit.
        let before = larger_turn(&w.legs, &rest, goals, start);
        let after = larger_turn(&w.legs, &rest, held, body);
        assert!(before > 5.0, "{before}°");
        assert!(
            after <= PLANTED_TURN_DEGREES + 1e-6,
            "{after}° (from {before}°)"
        );
    }

    const LEFT: DVec3 = DVec3::new(0.3, -0.2, 0.1);
    const RIGHT: DVec3 = DVec3::new(-0.1, 0.4, -0.5);

    #[test]
    fn one_foot_moves_the_body_by_its_blended_error() {
        for w in [0.0, 0.25, 1.0] {
            let alone = body_offset([(w, LEFT), (0.0, RIGHT)]);
            assert!((alone - w * LEFT).length() < 1e-15, "{w}: {alone}");
            let alone = body_offset([(0.0, LEFT), (w, RIGHT)]);
            assert!((alone - w * RIGHT).length() < 1e-15, "{w}: {alone}");
        }
    }

    #[test]
    fn equal_errors_move_the_body_by_them_and_leave_the_ik_nothing() {
        // Two chained feet (docs/math.md §11.5) in a blend: with one at full weight the body
        // moves by the whole error, so neither leg bends; with neither, by the share
        // w0 + w1 - w0 w1 (the larger weight and more), never jumping.
        for w in [0.0, 0.1, 0.41, 0.9, 1.0] {
            let full = body_offset([(1.0, LEFT), (w, LEFT)]);
            assert!((full - LEFT).length() < 1e-15, "{w}: {full}");
            let part = body_offset([(w, RIGHT), (0.5, RIGHT)]);
            let share = w + 0.5 - 0.5 * w;
            assert!((part - share * RIGHT).length() < 1e-15, "{w}: {part}");
        }
    }

    /// The made-up legs at rest, both feet planted with errors `e` (left, right): the body's
    /// height by `level` and the two legs' turns there (the larger of thigh's and shin's).
    fn levelled(e: [DVec3; 2]) -> (f64, [f64; 2]) {
        let w = walk();
        let bones = Bones {
            parents: &w.parents,
            offsets: &w.offsets,
            bind_rotations: &w.binds,
        };
        let rotations = vec![DQuat::IDENTITY; 7];
        let y = level(&bones, &w.legs, (&rotations, &POINTS), e, DVec3::ZERO);
        let turns = [0, 1].map(|f| {
            let goal = POINTS[w.legs[f].ankle] + e[f] - DVec3::new(0.0, y, 0.0);
            let solved = bend(&w.legs[f], &POINTS, goal);
            let angle = |q: DQuat| q.angle_between(DQuat::IDENTITY);
            angle(solved.thigh).max(angle(solved.shin))
        });
        (y, turns)
    }

    #[test]
    fn in_double_support_the_body_rises_until_both_legs_bend_alike() {
        // The right foot has 0.004 further to rise than the left; each leg's knee is bent
        // (0.88 from hip to ankle of 0.894 of bones), so the left can stretch that far.
        let (y, [left, right]) = levelled([DVec3::ZERO, DVec3::new(0.0, 0.004, 0.0)]);
        assert!(y > 0.0 && y < 0.004, "{y}");
        assert!((left - right).abs() < 1e-9, "{left} against {right}");
        // Less than the right leg's whole bend at the lower need.
        let w = walk();
        let solved = bend(&w.legs[1], &POINTS, POINTS[6] + DVec3::new(0.0, 0.004, 0.0));
        let whole = solved.thigh.angle_between(DQuat::IDENTITY);
        assert!(right < 0.75 * whole, "{right} against {whole}");
    }

    #[test]
    fn the_stretching_leg_stops_at_its_reach() {
        // 0.2 is far more than the left leg's slack (0.894 - 0.88): the body rises until that
        // leg is straight, with its foot still on its place.
        let (y, _) = levelled([DVec3::ZERO, DVec3::new(0.0, 0.2, 0.0)]);
        let reach = (POINTS[2] - POINTS[1]).length() + (POINTS[3] - POINTS[2]).length();
        let hip_to_goal = (POINTS[3] - DVec3::new(0.0, y, 0.0) - POINTS[1]).length();
        assert!(hip_to_goal <= reach, "{hip_to_goal} against {reach}");
        assert!(reach - hip_to_goal < 1e-9, "{hip_to_goal} against {reach}");
    }

    #[test]
    fn both_feet_split_across_and_come_down_to_the_lower() {
        let both = body_offset([(1.0, LEFT), (1.0, RIGHT)]);
        // Halfway across (0.1, -0.2): the mean of x and of z; in y the lower need, -0.2.
        assert!(
            (both - DVec3::new(0.1, -0.2, -0.2)).length() < 1e-15,
            "{both}"
        );
        // Either way round.
        let swapped = body_offset([(1.0, RIGHT), (1.0, LEFT)]);
        assert!((both - swapped).length() < 1e-15, "{swapped}");
    }

    #[test]
    fn the_offset_is_continuous_as_a_foot_blends_in() {
        // From the left alone to both feet in steps of 1e-4 of the weight: no jump larger than
        // the steps' share of the errors (|e| < 1 here, so a few steps' worth at most).
        let mut last = body_offset([(1.0, LEFT), (0.0, RIGHT)]);
        for i in 1..=10_000 {
            let w = f64::from(i) * 1e-4;
            let now = body_offset([(1.0, LEFT), (w, RIGHT)]);
            assert!((now - last).length() < 3e-4, "{w}: {last} to {now}");
            last = now;
        }
    }

    /// The walk's left leg with its knee `forward` in front of the hip–ankle line, at rest,
    /// solved by [`held_in_turn`] for its ankle raised by `rise`: the bend and the turn of its
    /// more-turned bone, in degrees.
    fn raised(forward: f64, rise: f64) -> (Bend, f64, DVec3) {
        let w = walk();
        let mut ends = POINTS.to_vec();
        ends[2].z = forward;
        let (mut starts, mut rotations, offsets) = at_rest(&w, &ends);
        let bones = Bones {
            parents: &w.parents,
            offsets: &offsets,
            bind_rotations: &w.binds,
        };
        let leg = &w.legs[0];
        let ankle = ends[leg.ankle];
        let goal = ankle + DVec3::Y * rise;
        let slack = FOOT_SLACK * ((ends[2] - ends[1]).length() + (ends[3] - ends[2]).length());
        let pose = Joints {
            rotations: &mut rotations,
            starts: &mut starts,
            ends: &mut ends,
        };
        let bend = held_in_turn(&bones, leg, &pose, (ankle, goal, slack), 1.0);
        let turn = bend.turn().to_degrees();
        (bend, turn, goal)
    }

    #[test]
    fn a_planted_leg_turns_at_most_its_limit_while_the_foot_stays_within_its_slack() {
        // Thigh and shin of 0.44 (hip 1.0, ankle 0.12), the knee 0.005 forward: nearly straight.
        let leg = 2.0 * (0.44f64 * 0.44 + 0.005 * 0.005).sqrt();
        let slack = FOOT_SLACK * leg;
        // Raised by 0.004, under the slack (0.0088): reaching it would turn the thigh from
        // 0.65° off the hip–ankle line to 5.5° (tan = 0.042 / 0.438), 4.9°, more than the
        // limit; the leg turns by the limit and the foot stops short, within the slack.
        let (bend, turn, goal) = raised(0.005, 0.004);
        assert!(
            (turn - PLANTED_TURN_DEGREES).abs() < 1e-6,
            "{turn}° against {PLANTED_TURN_DEGREES}°"
        );
        assert!((bend.ankle - goal).length() <= slack, "{}", bend.ankle);
        assert!((bend.ankle - goal).length() > 0.0);
        // Raised by 0.1: the limit would leave the foot far short, so it stops at the slack
        // and the leg bends as far as that needs.
        let (bend, turn, goal) = raised(0.005, 0.1);
        assert!(turn > PLANTED_TURN_DEGREES, "{turn}°");
        assert!(((bend.ankle - goal).length() - slack).abs() < 1e-9);
        // A bent leg reaches a small rise within the limit: planted exactly.
        let (bend, turn, goal) = raised(0.08, 0.004);
        assert!(turn < PLANTED_TURN_DEGREES, "{turn}°");
        assert!((bend.ankle - goal).length() < 1e-12);
    }
}
