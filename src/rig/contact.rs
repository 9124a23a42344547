//! Foot contact and foot sliding on a walk (docs/math.md §11.5): when a foot is planted, found
//! from the capture's own feet, and how well a retargeted clip keeps the planted foot still
//! and on the floor.

use std::ops::RangeInclusive;

use glam::DVec3;

use crate::rig::fk::Rig;
use crate::rig::motion::Motion;
use crate::rig::retarget::RootPlacement;

/// When a foot counts as planted (docs/math.md §11.5), in leg lengths and seconds so that it
/// holds for any skeleton's units and any frame rate. A contact starts where the foot is both
/// slow and low ([`ContactRule::enter_speed`], [`ContactRule::enter_height`]) and lasts while
/// it stays under the looser `leave_*` bounds (hysteresis: a foot wobbling about one bound
/// does not flicker in and out) and has not risen [`ContactRule::leave_lift`] above its lowest
/// point in the contact (the heel coming off); runs shorter than
/// [`ContactRule::min_duration`] are dropped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactRule {
    /// Leg lengths per second.
    pub enter_speed: f64,
    pub leave_speed: f64,
    /// Leg lengths above the foot's floor (the lowest height it reaches in the clip).
    pub enter_height: f64,
    pub leave_height: f64,
    /// Leg lengths above the lowest height of the foot since the contact began.
    pub leave_lift: f64,
    /// Seconds.
    pub min_duration: f64,
    /// The speed is the distance travelled over this window centred on the frame (seconds),
    /// which evens out a capture's frame-to-frame jitter.
    pub speed_window: f64,
}

/// The rule marionette uses (docs/math.md §11.5 says why these numbers).
pub const CONTACT: ContactRule = ContactRule {
    enter_speed: 0.5,
    leave_speed: 1.0,
    enter_height: 0.10,
    leave_height: 0.15,
    leave_lift: 0.02,
    min_duration: 0.05,
    speed_window: 1.0 / 30.0,
};

/// The contacts of one foot: runs of frame indices of `points` (its positions, one per frame,
/// `frame_time` seconds apart) under `rule`, heights measured above `floor`, lengths in units
/// of `leg`.
pub fn detect(
    points: &[DVec3],
    floor: f64,
    frame_time: f64,
    leg: f64,
    rule: &ContactRule,
) -> Vec<RangeInclusive<usize>> {
    let n = points.len();
    if n < 2 || !(frame_time > 0.0 && leg > 0.0) {
        return Vec::new();
    }
    let half = ((0.5 * rule.speed_window / frame_time).round() as usize).max(1);
    let speed = |i: usize| {
        let (a, b) = (i.saturating_sub(half), (i + half).min(n - 1));
        (points[b] - points[a]).length() / ((b - a) as f64 * frame_time) / leg
    };
    let height = |i: usize| (points[i].y - floor) / leg;
    let min_frames = (rule.min_duration / frame_time).ceil() as usize;
    let mut contacts = Vec::new();
    // A contact ended by the lift stays shut until the foot has swung (gone past a leave
    // bound), so that a heel coming off does not start a second contact at once.
    enum State {
        Free,
        /// The first frame and the lowest height since.
        Planted(usize, f64),
        Lifting,
    }
    let mut state = State::Free;
    for i in 0..n {
        let (v, h) = (speed(i), height(i));
        let slow_and_low = v <= rule.leave_speed && h <= rule.leave_height;
        state = match state {
            State::Planted(s, low) if slow_and_low && h - low <= rule.leave_lift => {
                State::Planted(s, low.min(h))
            }
            State::Planted(s, _) => {
                if i - s >= min_frames {
                    contacts.push(s..=i - 1);
                }
                if slow_and_low {
                    State::Lifting
                } else {
                    State::Free
                }
            }
            State::Lifting if slow_and_low => State::Lifting,
            State::Lifting | State::Free => {
                if v <= rule.enter_speed && h <= rule.enter_height {
                    State::Planted(i, h)
                } else {
                    State::Free
                }
            }
        };
    }
    if let State::Planted(s, _) = state
        && n - s >= min_frames
    {
        contacts.push(s..=n - 1);
    }
    contacts
}

/// The lowest height `points` reach: a capture's floor is not exactly at its y = 0.
pub fn lowest(points: &[DVec3]) -> f64 {
    points.iter().map(|p| p.y).fold(f64::INFINITY, f64::min)
}

/// The figures of [`measure`], in the rig's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootReport {
    /// The leg length the figures are compared with.
    pub leg_length: f64,
    /// The largest distance of a foot from its floor height while in contact (above or below).
    pub contact_height: f64,
    /// The largest horizontal travel of a foot during one of its contacts.
    pub sliding: f64,
    /// The mean horizontal distance between a foot's successive touch-downs (one gait cycle);
    /// the feet's horizontal travel over the clip when no foot touches down twice.
    pub stride: f64,
    /// Contacts counted, both feet.
    pub contacts: usize,
}

impl FootReport {
    /// The contact height as a fraction of the leg.
    pub fn height_fraction(&self) -> f64 {
        self.contact_height / self.leg_length
    }

    /// The sliding as a fraction of the stride (0 when there is no stride).
    pub fn sliding_fraction(&self) -> f64 {
        if self.stride > 0.0 {
            self.sliding / self.stride
        } else {
            0.0
        }
    }
}

fn horizontal(v: DVec3) -> f64 {
    DVec3::new(v.x, 0.0, v.z).length()
}

/// Measures two feet (`paths[f]`: foot f's position per frame) over their `contacts`
/// (docs/math.md §11.5): the largest distance from `floors[f]` in contact, the largest
/// horizontal path length over one contact, and the stride between touch-downs.
pub fn measure(
    paths: [&[DVec3]; 2],
    contacts: [&[RangeInclusive<usize>]; 2],
    floors: [f64; 2],
    leg_length: f64,
) -> FootReport {
    let mut report = FootReport {
        leg_length,
        contact_height: 0.0,
        sliding: 0.0,
        stride: 0.0,
        contacts: 0,
    };
    let mut gaps = Vec::new();
    for f in 0..2 {
        let path = paths[f];
        let at = |i: usize| path.get(i).copied();
        let mut touch_down: Option<DVec3> = None;
        for run in contacts[f] {
            let points: Vec<DVec3> = run.clone().filter_map(at).collect();
            let Some(&first) = points.first() else {
                continue;
            };
            report.contacts += 1;
            for p in &points {
                report.contact_height = report.contact_height.max((p.y - floors[f]).abs());
            }
            let travel: f64 = points.windows(2).map(|w| horizontal(w[1] - w[0])).sum();
            report.sliding = report.sliding.max(travel);
            if let Some(before) = touch_down {
                gaps.push(horizontal(first - before));
            }
            touch_down = Some(first);
        }
    }
    report.stride = if gaps.is_empty() {
        let travel = |p: &[DVec3]| match (p.first(), p.last()) {
            (Some(a), Some(b)) => horizontal(*b - *a),
            _ => 0.0,
        };
        travel(paths[0]).max(travel(paths[1]))
    } else {
        gaps.iter().sum::<f64>() / gaps.len() as f64
    };
    report
}

/// The positions of joints `feet` of `rig` posed over every frame of `motion`.
pub fn foot_paths(
    rig: &Rig,
    motion: &Motion,
    root: &RootPlacement,
    feet: [usize; 2],
) -> [Vec<DVec3>; 2] {
    let mut local = motion.new_local_pose();
    let mut pose = rig.new_pose();
    let mut paths = [
        Vec::with_capacity(motion.len()),
        Vec::with_capacity(motion.len()),
    ];
    for i in 0..motion.len() {
        motion.frame(i, &mut local);
        rig.pose(&local, root, &mut pose);
        for (path, &j) in paths.iter_mut().zip(&feet) {
            path.push(pose.ends.get(j).copied().unwrap_or(DVec3::ZERO));
        }
    }
    paths
}

/// A clip's own feet measured against their own contacts: `rig` (the capture's skeleton,
/// say) posed over `motion` at `source_fps`, each foot's floor the lowest height it reaches
/// (the capture's own figures, to compare a retarget with).
pub fn own_foot_report(
    rig: &Rig,
    motion: &Motion,
    root: &RootPlacement,
    feet: [usize; 2],
    leg_length: f64,
    source_fps: f64,
) -> FootReport {
    let paths = foot_paths(rig, motion, root, feet);
    let floors = [lowest(&paths[0]), lowest(&paths[1])];
    let contacts =
        [0, 1].map(|f| detect(&paths[f], floors[f], 1.0 / source_fps, leg_length, &CONTACT));
    measure(
        [&paths[0], &paths[1]],
        [&contacts[0], &contacts[1]],
        floors,
        leg_length,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A made-up walk at 120 fps, leg 1: each step lasts 60 frames; the foot rests at height
    /// 0.02 for 30 frames (the contact), then lifts along a sine arch 0.3 high while moving
    /// 1.2 forward over the next 30 (speed up to ~3.8 legs/s).
    fn synthetic_foot(steps: usize, phase: usize) -> Vec<DVec3> {
        let mut points = Vec::new();
        let mut x = 0.0;
        for i in 0..steps * 60 + phase {
            let t = (i + 60 - phase) % 60;
            let p = if t < 30 {
                DVec3::new(x, 0.02, 0.0)
            } else {
                let s = (t - 30) as f64 / 30.0;
                let ease = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
                DVec3::new(
                    x + 1.2 * ease,
                    0.02 + 0.3 * (std::f64::consts::PI * s).sin(),
                    0.0,
                )
            };
            if t == 59 {
                x += 1.2;
            }
            points.push(p);
        }
        points
    }

    #[test]
    fn a_synthetic_walk_has_its_contacts_found() {
        let points = synthetic_foot(4, 0);
        let contacts = detect(&points, lowest(&points), 1.0 / 120.0, 1.0, &CONTACT);
        // The planted runs are frames 60k..60k+29; the speed window (4 frames each side) and
        // the slow start of the swing add a few frames at the ends, never a whole step.
        assert_eq!(contacts.len(), 4, "{contacts:?}");
        for (k, run) in contacts.iter().enumerate() {
            let (start, end) = (60 * k, 60 * k + 29);
            assert!(
                run.start().abs_diff(start) <= 3 && run.end().abs_diff(end) <= 6,
                "contact {k}: {run:?} against {start}..={end}"
            );
        }
        // Measured on itself: no sliding, no height, a stride of 1.2.
        let report = measure([&points, &points], [&contacts, &contacts], [0.02; 2], 1.0);
        assert!(
            report.sliding < 0.05 && report.contact_height < 0.01,
            "{report:?}"
        );
        assert!((report.stride - 1.2).abs() < 1e-9, "{report:?}");
    }

    #[test]
    fn a_foot_in_the_air_or_moving_is_not_in_contact() {
        // Standing still 0.5 leg up: low speed, not low.
        let hover = vec![DVec3::new(0.0, 0.5, 0.0); 100];
        assert!(detect(&hover, 0.0, 1.0 / 120.0, 1.0, &CONTACT).is_empty());
        // Gliding along the floor at 2 legs/s: low, not slow.
        let glide: Vec<DVec3> = (0..100)
            .map(|i| DVec3::new(2.0 * i as f64 / 120.0, 0.0, 0.0))
            .collect();
        assert!(detect(&glide, 0.0, 1.0 / 120.0, 1.0, &CONTACT).is_empty());
        // A touch of 5 frames (1/24 s) is shorter than the minimum.
        let mut tap = hover.clone();
        for p in &mut tap[40..45] {
            p.y = 0.0;
        }
        assert!(detect(&tap, 0.0, 1.0 / 120.0, 1.0, &CONTACT).is_empty());
    }

    #[test]
    fn the_rule_holds_at_another_frame_rate_and_scale() {
        // The same walk at 60 fps (every other frame), in centimetres: the same contacts.
        let points: Vec<DVec3> = synthetic_foot(4, 0)
            .iter()
            .step_by(2)
            .map(|p| *p * 100.0)
            .collect();
        let contacts = detect(&points, lowest(&points), 1.0 / 60.0, 100.0, &CONTACT);
        assert_eq!(contacts.len(), 4, "{contacts:?}");
        for (k, run) in contacts.iter().enumerate() {
            assert!(run.start().abs_diff(30 * k) <= 2, "{run:?}");
        }
    }
}
