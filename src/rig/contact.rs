//! Foot contact and foot sliding on a walk (docs/math.md §11.5): how well a retargeted clip
//! keeps the stance foot planted.

use glam::DVec3;

use crate::rig::fk::Rig;
use crate::rig::motion::Motion;
use crate::rig::retarget::RootPlacement;

/// The figures of [`foot_report`], in the rig's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootReport {
    /// The leg length the figures are compared with.
    pub leg_length: f64,
    /// The largest height of the lower foot above the floor, over the frames.
    pub contact_height: f64,
    /// The largest horizontal travel of a foot during one of its contacts.
    pub sliding: f64,
    /// The mean horizontal distance between a foot's successive contacts (one gait cycle);
    /// the root's horizontal travel over the clip when no foot touches down twice.
    pub stride: f64,
    /// Contacts counted (runs of frames with the same foot in contact).
    pub contacts: usize,
}

fn horizontal(v: DVec3) -> f64 {
    DVec3::new(v.x, 0.0, v.z).length()
}

/// A foot is in contact while it is the lower one and at most this fraction of the leg length
/// above the floor.
pub const CONTACT_FRACTION: f64 = 0.05;

/// Poses `rig` over every frame of `motion` and measures its two `feet` (joint indices)
/// (docs/math.md §11.5). The floor is the lowest height either foot reaches in the clip (a
/// capture's floor is not exactly at its y = 0). The contact height is the largest height of
/// the lower foot (in a walk one foot is always planted) above the floor. A foot is in contact
/// while it is the lower one and within [`CONTACT_FRACTION`] of the leg length of the floor; a
/// contact is a run of such frames, its sliding the horizontal path length of that foot over
/// the run.
pub fn foot_report(
    rig: &Rig,
    motion: &Motion,
    root: &RootPlacement,
    feet: [usize; 2],
    leg_length: f64,
) -> FootReport {
    let mut local = motion.new_local_pose();
    let mut pose = rig.new_pose();
    let mut frames = Vec::with_capacity(motion.len());
    for i in 0..motion.len() {
        motion.frame(i, &mut local);
        rig.pose(&local, root, &mut pose);
        let at = |j: usize| pose.ends.get(j).copied().unwrap_or(DVec3::ZERO);
        frames.push((at(feet[0]), at(feet[1]), pose.ends[0]));
    }
    let floor = frames
        .iter()
        .map(|(a, b, _)| a.y.min(b.y))
        .fold(f64::INFINITY, f64::min);
    let mut report = FootReport {
        leg_length,
        contact_height: 0.0,
        sliding: 0.0,
        stride: 0.0,
        contacts: 0,
    };
    let mut current: Option<(usize, DVec3, f64)> = None;
    let mut touch_downs: [Vec<DVec3>; 2] = [Vec::new(), Vec::new()];
    let (mut first_root, mut last_root) = (None, DVec3::ZERO);
    for &(a, b, root_at) in &frames {
        let (foot, p) = if a.y <= b.y { (0, a) } else { (1, b) };
        report.contact_height = report.contact_height.max(p.y - floor);
        first_root.get_or_insert(root_at);
        last_root = root_at;
        if p.y - floor > CONTACT_FRACTION * leg_length {
            current = None;
            continue;
        }
        current = match current {
            Some((f, last, travelled)) if f == foot => {
                let travelled = travelled + horizontal(p - last);
                report.sliding = report.sliding.max(travelled);
                Some((f, p, travelled))
            }
            _ => {
                report.contacts += 1;
                touch_downs[foot].push(p);
                Some((foot, p, 0.0))
            }
        };
    }
    let gaps: Vec<f64> = touch_downs
        .iter()
        .flat_map(|t| t.windows(2).map(|w| horizontal(w[1] - w[0])))
        .collect();
    report.stride = if gaps.is_empty() {
        first_root.map_or(0.0, |f| horizontal(last_root - f))
    } else {
        gaps.iter().sum::<f64>() / gaps.len() as f64
    };
    report
}
