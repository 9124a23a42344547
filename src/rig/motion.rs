//! The motion: per AMC frame the local rotation `M` of every bone and the root translation;
//! frame selection by AMC frame number and resampling to an output rate (docs/math.md §3).

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use glam::{DQuat, DVec3};

use crate::formats::amc::Amc;
use crate::rig::RigError;
use crate::rig::skeleton::Skeleton;

/// CMU captures at 120 frames per second; AMC files do not say.
pub const DEFAULT_SOURCE_FPS: f64 = 120.0;
/// The default output rate: every 4th frame of a 120 fps capture.
pub const DEFAULT_FPS: f64 = 30.0;
/// The highest frame rate accepted for either rate.
pub const MAX_FPS: f64 = 100_000.0;
/// The output rate may be at most this many times the source rate.
pub const MAX_UPSAMPLING: f64 = 100.0;

/// `--frames A..B`: AMC frame numbers, half-open. `A..` runs to the end, `..B` from the start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    pub start: Option<u64>,
    pub end: Option<u64>,
}

impl FrameRange {
    /// Every frame.
    pub const ALL: FrameRange = FrameRange {
        start: None,
        end: None,
    };

    pub fn contains(&self, number: u64) -> bool {
        self.start.is_none_or(|a| number >= a) && self.end.is_none_or(|b| number < b)
    }
}

impl FromStr for FrameRange {
    type Err = RigError;

    fn from_str(text: &str) -> Result<Self, RigError> {
        let syntax = || RigError::FrameRangeSyntax {
            text: text.to_string(),
        };
        let (a, b) = text.trim().split_once("..").ok_or_else(syntax)?;
        let parse = |s: &str| -> Result<Option<u64>, RigError> {
            let s = s.trim();
            if s.is_empty() {
                Ok(None)
            } else {
                s.parse::<u64>().map(Some).map_err(|_| syntax())
            }
        };
        let range = FrameRange {
            start: parse(a)?,
            end: parse(b)?,
        };
        if let (Some(a), Some(b)) = (range.start, range.end)
            && a >= b
        {
            return Err(syntax());
        }
        Ok(range)
    }
}

impl fmt::Display for FrameRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(a) = self.start {
            write!(f, "{a}")?;
        }
        write!(f, "..")?;
        if let Some(b) = self.end {
            write!(f, "{b}")?;
        }
        Ok(())
    }
}

/// Source and output frame rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Frames per second of the capture (`--source-fps`, CMU: 120).
    pub source_fps: f64,
    /// Frames per second to sample at (`--fps`).
    pub fps: f64,
}

impl Default for Timing {
    fn default() -> Self {
        Timing {
            source_fps: DEFAULT_SOURCE_FPS,
            fps: DEFAULT_FPS,
        }
    }
}

impl Timing {
    /// Checks both rates are positive, finite and at most [`MAX_FPS`], and that the output
    /// rate is at most [`MAX_UPSAMPLING`] times the source rate (so a clip's output frame count
    /// stays bounded by its source frame count).
    pub fn new(source_fps: f64, fps: f64) -> Result<Timing, RigError> {
        for (what, value) in [("--source-fps", source_fps), ("--fps", fps)] {
            if !(value.is_finite() && value > 0.0 && value <= MAX_FPS) {
                return Err(RigError::InvalidFrameRate { what, value });
            }
        }
        if fps > source_fps * MAX_UPSAMPLING {
            return Err(RigError::InvalidFrameRate {
                what: "--fps",
                value: fps,
            });
        }
        Ok(Timing { source_fps, fps })
    }

    /// Source frames per output frame (4 for 120 → 30).
    pub fn step(&self) -> f64 {
        self.source_fps / self.fps
    }
}

/// The local state of one frame: what FK needs. Allocate once with [`Motion::new_local_pose`]
/// (or [`LocalPose::rest`]) and refill it every frame.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalPose {
    /// The AMC frame number; fractional for an interpolated sample, 0 for the rest pose.
    pub frame: f64,
    /// The AMC root translation `(tx, ty, tz)`, in file units (not yet added to `position`).
    pub root_translation: DVec3,
    /// Per skeleton bone the local rotation `M_k`; entry 0 is the root rotation `M_root`.
    pub rotations: Vec<DQuat>,
}

impl LocalPose {
    /// The rest pose of a skeleton with `bones` bones: no translation, every rotation identity.
    pub fn rest(bones: usize) -> LocalPose {
        LocalPose {
            frame: 0.0,
            root_translation: DVec3::ZERO,
            rotations: vec![DQuat::IDENTITY; bones],
        }
    }
}

/// The selected AMC frames, converted to local rotations.
#[derive(Clone, Debug)]
pub struct Motion {
    /// The AMC the motion came from.
    pub path: PathBuf,
    bones: usize,
    numbers: Vec<u64>,
    root_translations: Vec<DVec3>,
    /// `frames * bones` rotations, frame-major.
    rotations: Vec<DQuat>,
}

impl Motion {
    /// Converts the frames of `amc` whose numbers lie in `range` (docs/math.md eq. (2)).
    pub fn from_amc(skeleton: &Skeleton, amc: &Amc, range: FrameRange) -> Result<Motion, RigError> {
        let bones = skeleton.len();
        let selected: Vec<_> = amc
            .frames
            .iter()
            .filter(|frame| range.contains(frame.number))
            .collect();
        if selected.is_empty() {
            return match (amc.frames.first(), amc.frames.last()) {
                (Some(first), Some(last)) => Err(RigError::EmptyFrameRange {
                    path: amc.path.clone(),
                    range: range.to_string(),
                    first: first.number,
                    last: last.number,
                }),
                _ => Err(RigError::NoFrames {
                    path: amc.path.clone(),
                }),
            };
        }
        let mut motion = Motion {
            path: amc.path.clone(),
            bones,
            numbers: Vec::with_capacity(selected.len()),
            root_translations: Vec::with_capacity(selected.len()),
            rotations: Vec::with_capacity(selected.len() * bones),
        };
        for frame in selected {
            motion.numbers.push(frame.number);
            let mut translation = DVec3::ZERO;
            for (axis, channel) in skeleton.root_translation_channels.iter().enumerate() {
                if let Some(value) = channel.and_then(|c| frame.root.get(c)) {
                    translation[axis] = *value;
                }
            }
            motion.root_translations.push(translation);
            for bone in &skeleton.bones {
                let values: &[f64] = match bone.asf_index {
                    None => &frame.root,
                    Some(index) => frame.bones.get(index).map(Vec::as_slice).unwrap_or(&[]),
                };
                motion.rotations.push(bone.local_rotation(values));
            }
        }
        Ok(motion)
    }

    /// Builds a motion from explicit per-frame data (tests, procedural clips).
    /// `rotations` holds `numbers.len() * bones` local rotations, frame-major.
    /// Returns `None` when the lengths disagree or there is no frame.
    pub fn from_parts(
        path: PathBuf,
        bones: usize,
        numbers: Vec<u64>,
        root_translations: Vec<DVec3>,
        rotations: Vec<DQuat>,
    ) -> Option<Motion> {
        let frames = numbers.len();
        (frames > 0 && root_translations.len() == frames && rotations.len() == frames * bones)
            .then_some(Motion {
                path,
                bones,
                numbers,
                root_translations,
                rotations,
            })
    }

    /// Number of selected source frames (never 0).
    pub fn len(&self) -> usize {
        self.numbers.len()
    }

    /// Always false: a motion holds at least one frame.
    pub fn is_empty(&self) -> bool {
        self.numbers.is_empty()
    }

    /// Number of bones per frame, the root included.
    pub fn bones(&self) -> usize {
        self.bones
    }

    /// The AMC frame numbers of the selected frames.
    pub fn frame_numbers(&self) -> &[u64] {
        &self.numbers
    }

    /// The AMC root translation of source frame `i` (`i < len()`).
    pub fn root_translation(&self, i: usize) -> DVec3 {
        self.root_translations
            .get(i)
            .copied()
            .unwrap_or(DVec3::ZERO)
    }

    /// A pose buffer of the right size, to be refilled by [`Motion::frame`] and [`Motion::sample`].
    pub fn new_local_pose(&self) -> LocalPose {
        LocalPose::rest(self.bones)
    }

    /// Copies source frame `i` (clamped to the last frame) into `out`. No allocation when `out`
    /// already has the right size.
    pub fn frame(&self, i: usize, out: &mut LocalPose) {
        let i = i.min(self.len() - 1);
        out.frame = self.numbers[i] as f64;
        out.root_translation = self.root_translations[i];
        out.rotations.clear();
        out.rotations
            .extend_from_slice(&self.rotations[i * self.bones..(i + 1) * self.bones]);
    }

    /// Samples at a fractional source position `u` (0 = first selected frame), clamped to the
    /// clip: slerp of every local rotation and lerp of the root translation between the two
    /// neighbouring frames (docs/math.md eq. (3)). An integral `u` copies that frame exactly.
    pub fn sample_at(&self, u: f64, out: &mut LocalPose) {
        let last = (self.len() - 1) as f64;
        let u = if u.is_finite() {
            u.clamp(0.0, last)
        } else {
            0.0
        };
        let nearest = u.round();
        if (u - nearest).abs() <= 1e-9 {
            self.frame(nearest as usize, out);
            return;
        }
        let i = u.floor() as usize;
        let t = u - i as f64;
        let j = (i + 1).min(self.len() - 1);
        out.frame = self.numbers[i] as f64 + t * (self.numbers[j] as f64 - self.numbers[i] as f64);
        out.root_translation = self.root_translations[i].lerp(self.root_translations[j], t);
        out.rotations.clear();
        let a = &self.rotations[i * self.bones..(i + 1) * self.bones];
        let b = &self.rotations[j * self.bones..(j + 1) * self.bones];
        out.rotations
            .extend(a.iter().zip(b).map(|(qa, qb)| qa.slerp(*qb, t)));
    }

    /// Number of output frames at `timing`: every output time from the first selected frame up
    /// to the last one (86 for 343 frames at 120 → 30 fps).
    pub fn sample_count(&self, timing: &Timing) -> usize {
        let span = (self.len() - 1) as f64;
        ((span / timing.step()) + 1e-9).floor() as usize + 1
    }

    /// Samples output frame `i` at `timing` into `out` (source position `i * source_fps / fps`).
    pub fn sample(&self, i: usize, timing: &Timing, out: &mut LocalPose) {
        self.sample_at(i as f64 * timing.step(), out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::amc::AmcFrame;
    use crate::formats::asf::AngleUnit;
    use crate::rig::testing::small_humanoid;
    use std::f64::consts::FRAC_PI_2;

    fn skeleton() -> Skeleton {
        Skeleton::from_asf(&small_humanoid()).unwrap()
    }

    /// Frames numbered `numbers`; frame i has root translation (i, 0, 0) and spine rz = i * 10°.
    fn amc(skeleton: &Skeleton, numbers: std::ops::RangeInclusive<u64>) -> Amc {
        let frames = numbers
            .enumerate()
            .map(|(i, number)| {
                let mut bones: Vec<Vec<f64>> = skeleton.bones[1..]
                    .iter()
                    .map(|b| vec![0.0; b.rotation_channels.len()])
                    .collect();
                bones[4][2] = (i as f64 * 10.0).to_radians();
                AmcFrame {
                    number,
                    line: 0,
                    root: [i as f64, 0.0, 0.0, 0.0, 0.0, 0.0],
                    bones,
                }
            })
            .collect();
        Amc {
            path: PathBuf::from("test.amc"),
            angle: AngleUnit::Degrees,
            frames,
            warnings: Vec::new(),
        }
    }

    #[test]
    fn frame_ranges_parse_half_open() {
        let range: FrameRange = "3..6".parse().unwrap();
        assert_eq!(
            range,
            FrameRange {
                start: Some(3),
                end: Some(6)
            }
        );
        assert!(range.contains(3) && range.contains(5) && !range.contains(6));
        assert_eq!(
            "10..".parse::<FrameRange>().unwrap(),
            FrameRange {
                start: Some(10),
                end: None
            }
        );
        assert_eq!(
            "..4".parse::<FrameRange>().unwrap(),
            FrameRange {
                start: None,
                end: Some(4)
            }
        );
        for bad in ["6..3", "5..5", "3", "a..b", "1...3"] {
            assert!(bad.parse::<FrameRange>().is_err(), "{bad}");
        }
    }

    #[test]
    fn frames_are_selected_by_amc_number() {
        let skeleton = skeleton();
        let motion =
            Motion::from_amc(&skeleton, &amc(&skeleton, 1..=10), "3..6".parse().unwrap()).unwrap();
        assert_eq!(motion.frame_numbers(), &[3, 4, 5]);
        // Frame 3 is the third frame: root translation x = 2.
        assert_eq!(motion.root_translation(0), DVec3::new(2.0, 0.0, 0.0));
    }

    #[test]
    fn a_range_outside_the_clip_is_an_error() {
        let skeleton = skeleton();
        let error = Motion::from_amc(
            &skeleton,
            &amc(&skeleton, 1..=10),
            "20..30".parse().unwrap(),
        )
        .unwrap_err();
        assert!(error.to_string().contains("1..=10"), "{error}");
    }

    #[test]
    fn root_rotation_follows_the_root_order() {
        let skeleton = skeleton();
        let mut clip = amc(&skeleton, 1..=1);
        clip.frames[0].root = [1.0, 2.0, 3.0, FRAC_PI_2, 0.0, 0.0];
        let motion = Motion::from_amc(&skeleton, &clip, FrameRange::ALL).unwrap();
        let mut pose = motion.new_local_pose();
        motion.frame(0, &mut pose);
        assert_eq!(pose.root_translation, DVec3::new(1.0, 2.0, 3.0));
        assert!((pose.rotations[0] * DVec3::Y - DVec3::Z).length() < 1e-12);
    }

    #[test]
    fn integral_ratio_takes_every_fourth_frame_exactly() {
        // 343 frames at 120 fps sampled at 30 fps: frames 1, 5, ..., 341, i.e. 86 samples.
        let skeleton = skeleton();
        let motion =
            Motion::from_amc(&skeleton, &amc(&skeleton, 1..=343), FrameRange::ALL).unwrap();
        let timing = Timing::default();
        assert_eq!(motion.sample_count(&timing), 86);
        let mut sampled = motion.new_local_pose();
        let mut exact = motion.new_local_pose();
        motion.sample(2, &timing, &mut sampled);
        motion.frame(8, &mut exact);
        assert_eq!(sampled, exact);
        assert_eq!(sampled.frame, 9.0);
    }

    #[test]
    fn fractional_ratio_slerps_rotations_and_lerps_the_root() {
        // 120 → 80 fps: output frame 1 lies halfway between source frames 1 and 2 (0-based),
        // where the spine turns 10° and 20° about z and the root sits at x = 1 and 2.
        let skeleton = skeleton();
        let motion = Motion::from_amc(&skeleton, &amc(&skeleton, 1..=4), FrameRange::ALL).unwrap();
        let timing = Timing::new(120.0, 80.0).unwrap();
        let mut pose = motion.new_local_pose();
        motion.sample(1, &timing, &mut pose);
        assert!((pose.frame - 2.5).abs() < 1e-12);
        assert!((pose.root_translation - DVec3::new(1.5, 0.0, 0.0)).length() < 1e-12);
        let expected = DQuat::from_rotation_z(15f64.to_radians());
        assert!(pose.rotations[5].angle_between(expected) < 1e-12);
        assert_eq!(motion.sample_count(&timing), 3);
    }

    #[test]
    fn a_non_positive_frame_rate_is_an_error() {
        assert!(Timing::new(120.0, 0.0).is_err());
        assert!(Timing::new(f64::NAN, 30.0).is_err());
    }

    #[test]
    fn absurd_frame_rates_are_errors_not_endless_runs() {
        // 1e300 fps would make the output frame count overflow; 1e9 would ask for 3e9 frames.
        assert!(Timing::new(120.0, 1e300).is_err());
        assert!(Timing::new(120.0, 1e9).is_err());
        assert!(Timing::new(1e300, 30.0).is_err());
        // Up to 100 times the source rate is fine.
        assert!(Timing::new(120.0, 12_000.0).is_ok());
        assert!(Timing::new(120.0, 12_001.0).is_err());
    }
}
