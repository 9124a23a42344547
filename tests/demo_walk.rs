//! The demo's walk (issue 6, "Looping walk"): the feet alternate, the lowest foot joint stays on
//! the floor, the loop closes, and the clip is what an AMC reader and the rig make of it.
//! Joint positions come from the rig's forward kinematics, not from the generator.

use std::sync::OnceLock;

use glam::DVec3;
use marionette::demo::DemoCharacter;
use marionette::rig::{FrameRange, GlobalPose, Motion, Rig, Skeleton};

/// Metres per ASF unit (docs/formats.md, "CMU's skeletons").
const METRES: f64 = 0.0564444;

struct Clip {
    character: DemoCharacter,
    skeleton: Skeleton,
    /// Per frame, the rig's FK with the root at ASF position + the frame's translation.
    poses: Vec<GlobalPose>,
}

fn clip() -> &'static Clip {
    static CLIP: OnceLock<Clip> = OnceLock::new();
    CLIP.get_or_init(|| {
        let character = DemoCharacter::build().expect("the demo builds");
        let skeleton = Skeleton::from_asf(&character.asf).expect("the demo ASF is a skeleton");
        let rig = Rig::unadapted(&skeleton);
        let motion = Motion::from_amc(&skeleton, &character.amc, FrameRange::ALL).unwrap();
        let mut local = motion.new_local_pose();
        let poses = (0..motion.len())
            .map(|i| {
                motion.frame(i, &mut local);
                let mut pose = rig.new_pose();
                let root = skeleton.root_position + local.root_translation;
                rig.pose_with_root(&local, root, &mut pose);
                pose
            })
            .collect();
        Clip {
            character,
            skeleton,
            poses,
        }
    })
}

fn bone(name: &str) -> usize {
    clip()
        .skeleton
        .bone_index(name)
        .unwrap_or_else(|| panic!("no bone {name}"))
}

/// The ankle, ball and toe tip of one side: the ends of `tibia`, `foot` and `toes`.
fn lowest_foot_joint(pose: &GlobalPose, side: &str) -> f64 {
    ["tibia", "foot", "toes"]
        .iter()
        .map(|b| pose.ends[bone(&format!("{side}{b}"))].y)
        .fold(f64::INFINITY, f64::min)
}

/// Toes to head joint in the rest pose: the body height the issue measures against.
fn body_height() -> f64 {
    let rest = clip().skeleton.rest_joints();
    let lowest = rest.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    rest[bone("head")].y - lowest
}

#[test]
fn clip_lasts_two_to_four_seconds_at_120_fps() {
    let c = &clip().character;
    assert_eq!(c.source_fps, 120.0);
    // loop_frames distinct frames, plus the closing frame that repeats the first.
    assert_eq!(c.amc.frames.len(), c.loop_frames + 1);
    let seconds = c.loop_frames as f64 / c.source_fps;
    assert!((2.0..=4.0).contains(&seconds), "{seconds} s");
    // A whole number of output frames at 30 fps, so the GIF loops on a frame boundary.
    assert_eq!(c.loop_frames % 4, 0);
}

#[test]
fn frames_are_numbered_from_one_like_cmu() {
    let numbers: Vec<u64> = clip()
        .character
        .amc
        .frames
        .iter()
        .map(|f| f.number)
        .collect();
    assert_eq!(numbers, (1..=numbers.len() as u64).collect::<Vec<_>>());
}

#[test]
fn asf_and_amc_read_back_without_warnings() {
    let c = &clip().character;
    assert!(c.asf.warnings.is_empty(), "{:?}", c.asf.warnings);
    assert!(c.amc.warnings.is_empty(), "{:?}", c.amc.warnings);
}

#[test]
fn loop_closes_the_last_frame_is_the_first_moved_forward() {
    let (c, poses) = (&clip().character, &clip().poses);
    let (first, last) = (&poses[0], &poses[c.loop_frames]);
    for (k, (a, b)) in first.ends.iter().zip(&last.ends).enumerate() {
        let moved = *a + c.loop_offset;
        assert!(
            (moved - *b).length() < 1e-9,
            "joint {k}: {a} + {} != {b}",
            c.loop_offset
        );
    }
    // The local values repeat exactly: the AMC's bone lines of the two frames are equal.
    let (f0, fl) = (&c.amc.frames[0], &c.amc.frames[c.loop_frames]);
    assert_eq!(f0.bones, fl.bones);
    assert_eq!(f0.root[3..], fl.root[3..]);
}

#[test]
fn loop_is_smooth_across_the_seam() {
    // Played in a loop, the frame after the closing one is frame 1 moved by the loop offset. No
    // joint may accelerate across the seam more than it does anywhere inside the clip: a jerk at
    // the seam (a root travel that does not wrap around, a pose that does not repeat) would.
    let (c, poses) = (&clip().character, &clip().poses);
    let n = c.loop_frames;
    for k in 0..poses[0].ends.len() {
        let at = |f: usize| poses[f].ends[k];
        let inside = (1..n)
            .map(|f| (at(f + 1) - 2.0 * at(f) + at(f - 1)).length())
            .fold(0.0, f64::max);
        let after = at(1) + c.loop_offset;
        let seam = (after - 2.0 * at(n) + at(n - 1)).length();
        assert!(
            seam <= inside * (1.0 + 1e-9) + 1e-12,
            "joint {k}: {seam} across the seam, at most {inside} inside"
        );
    }
}

#[test]
fn walks_forward_along_plus_z_at_a_walking_speed() {
    let c = &clip().character;
    let seconds = c.loop_frames as f64 / c.source_fps;
    let speed = c.loop_offset.z * METRES / seconds;
    // Adults walk at 0.8-1.6 m/s; the demo should not drift sideways.
    assert!((0.8..=1.6).contains(&speed), "{speed} m/s");
    assert!(c.loop_offset.x.abs() < 1e-9 && c.loop_offset.y == 0.0);
}

#[test]
fn pelvis_bobs_a_few_centimetres() {
    // The pelvis rises and falls 2-6 cm a step in a normal walk.
    let heights: Vec<f64> = clip().poses.iter().map(|p| p.ends[0].y * METRES).collect();
    let (lo, hi) = heights
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &h| (lo.min(h), hi.max(h)));
    assert!((0.02..=0.06).contains(&(hi - lo)), "{} m", hi - lo);
}

#[test]
fn lowest_foot_joint_stays_within_two_percent_of_body_height_of_the_floor() {
    let tolerance = 0.02 * body_height();
    let poses = &clip().poses;
    let near = poses
        .iter()
        .filter(|p| {
            let lowest = lowest_foot_joint(p, "l").min(lowest_foot_joint(p, "r"));
            lowest.abs() <= tolerance
        })
        .count();
    assert!(
        near as f64 >= 0.9 * poses.len() as f64,
        "{near} of {} frames",
        poses.len()
    );
}

#[test]
fn feet_never_sink_below_the_floor() {
    let tolerance = 0.02 * body_height();
    for (f, p) in clip().poses.iter().enumerate() {
        for side in ["l", "r"] {
            let y = lowest_foot_joint(p, side);
            assert!(y >= -tolerance, "frame {f}: {side} foot at {y}");
        }
    }
}

#[test]
fn feet_alternate_one_always_down_each_lifting_once_a_stride() {
    // A foot is lifted when its lowest joint is more than 3 cm up. Walking, not running: never
    // both at once. Over the loop each foot lifts once per stride, and the lifts alternate.
    let lifted = |p: &GlobalPose, side: &str| lowest_foot_joint(p, side) * METRES > 0.03;
    let poses = &clip().poses;
    let n = clip().character.loop_frames;
    let mut lifts = Vec::new();
    for f in 0..n {
        let p = &poses[f];
        assert!(
            !(lifted(p, "l") && lifted(p, "r")),
            "frame {f}: both feet in the air"
        );
        for side in ["l", "r"] {
            // A lift starts where the foot is up and was not in the previous frame (cyclic).
            if lifted(p, side) && !lifted(&poses[(f + n - 1) % n], side) {
                lifts.push((f, side));
            }
        }
    }
    let strides = n / 132;
    assert_eq!(lifts.len(), 2 * strides, "{lifts:?}");
    for pair in lifts.windows(2) {
        assert_ne!(pair[0].1, pair[1].1, "{lifts:?}");
    }
}

/// The largest distance a foot joint slides along the floor while it stays within 1 mm of it
/// (a joint on the floor is within half a millimetre of it), in metres, and where.
fn largest_slide() -> (f64, String) {
    let poses = &clip().poses;
    let mut largest = (0.0, String::new());
    for side in ["l", "r"] {
        for name in ["foot", "toes"] {
            let k = bone(&format!("{side}{name}"));
            let mut contact_start: Option<DVec3> = None;
            for (f, p) in poses.iter().enumerate() {
                let at = p.ends[k];
                if at.y * METRES > 0.001 {
                    contact_start = None;
                    continue;
                }
                let start = *contact_start.get_or_insert(at);
                let slide = DVec3::new(at.x - start.x, 0.0, at.z - start.z).length() * METRES;
                if slide > largest.0 {
                    largest = (slide, format!("{side}{name} at frame {f}"));
                }
            }
        }
    }
    largest
}

#[test]
fn planted_feet_barely_slide() {
    // A planted foot joint slides less than 2 cm (about 1% of the body's height) over a whole
    // contact. The walk has no foot IK: in double support the two legs do not quite agree, and
    // the rear toes take some of the difference as they push off.
    let (slide, at) = largest_slide();
    assert!(slide < 0.02, "{at}: slid {slide} m");
}

#[test]
fn every_value_stays_within_its_dof_limits() {
    let c = &clip().character;
    for frame in &c.amc.frames {
        for (bone, values) in c.asf.bones.iter().zip(&frame.bones) {
            for ((&v, &(lo, hi)), dof) in values.iter().zip(&bone.limits).zip(&bone.dofs) {
                assert!(
                    (lo..=hi).contains(&v),
                    "frame {}: {} {:?} = {} deg outside {}..{}",
                    frame.number,
                    bone.name,
                    dof,
                    v.to_degrees(),
                    lo.to_degrees(),
                    hi.to_degrees()
                );
            }
        }
    }
}

#[test]
fn arms_swing_opposite_to_the_legs() {
    // When the left thigh is furthest forward, the left hand is behind the right one.
    let poses = &clip().poses;
    let knee_forward = |p: &GlobalPose| p.ends[bone("lfemur")].z - p.ends[0].z;
    let f = (0..poses.len())
        .max_by(|&a, &b| knee_forward(&poses[a]).total_cmp(&knee_forward(&poses[b])))
        .unwrap();
    let (l, r) = (
        poses[f].ends[bone("lhand")].z,
        poses[f].ends[bone("rhand")].z,
    );
    assert!(l < r, "frame {f}: left hand at z {l}, right at {r}");
}
