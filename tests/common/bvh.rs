//! BVH forward kinematics written out in the tests, independently of the library: a joint's
//! rotation is the product of its rotation channels in listed order, `G_j = G_parent R_j`,
//! `p_j = p_parent + G_parent offset_j`, a position channel replaces that axis of the offset.

use glam::{DQuat, DVec3};
use marionette::formats::bvh::Bvh;

/// One frame of a BVH posed.
pub struct BvhPose {
    /// `R_j`, the rotation the joint's channels give.
    pub locals: Vec<DQuat>,
    /// `G_j`.
    pub globals: Vec<DQuat>,
    /// The joints' positions.
    pub positions: Vec<DVec3>,
    /// The End Site positions, for joints that have one.
    pub end_sites: Vec<Option<DVec3>>,
}

/// Frame `frame` of `bvh` (`None`: every channel 0, the OFFSET pose).
pub fn bvh_pose(bvh: &Bvh, frame: Option<usize>) -> BvhPose {
    let zeros = vec![0.0; bvh.channel_count];
    let values = frame.map_or(&zeros[..], |i| bvh.frame(i));
    let mut pose = BvhPose {
        locals: Vec::new(),
        globals: Vec::new(),
        positions: Vec::new(),
        end_sites: Vec::new(),
    };
    for joint in &bvh.joints {
        let value = |i: usize| values[joint.first_value + i];
        let r = joint
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_rotation())
            .fold(DQuat::IDENTITY, |r, (i, c)| {
                r * DQuat::from_axis_angle(DVec3::AXES[c.axis()], value(i).to_radians())
            });
        let mut offset = joint.offset;
        if frame.is_some() {
            for (i, c) in joint.channels.iter().enumerate() {
                if !c.is_rotation() {
                    offset[c.axis()] = value(i);
                }
            }
        }
        let (g, p) = match joint.parent {
            None => (r, offset),
            Some(q) => (
                pose.globals[q] * r,
                pose.positions[q] + pose.globals[q] * offset,
            ),
        };
        pose.locals.push(r);
        pose.globals.push(g);
        pose.positions.push(p);
        pose.end_sites.push(joint.end_site.map(|e| p + g * e));
    }
    pose
}
