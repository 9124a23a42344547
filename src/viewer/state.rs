//! What the viewer shows, apart from the GPU objects: the character, the look (view, overlay,
//! skinning, compare, upload path), the playback position and the camera offsets, together a
//! [`Scene`]. A key changes this state; the window loop then rebuilds what depends on it
//! (docs/viewer.md, "Controls").

use glam::{Quat, Vec3};

use crate::character::Character;
use crate::gpu::palette::UploadStrategy;
use crate::render::animation::FrameLook;
use crate::render::camera::Camera;
use crate::render::framing::CameraMode;
use crate::render::gltf_character::GltfCharacter;
use crate::render::overlay::Overlay;
use crate::render::upload::{Skinning, UploadPath};
use crate::render::views::{View, view_legend};

/// What the window plays: a rigged character (OBJ, rig, weights and a capture, or the demo),
/// or a glTF character with its own clip (`view --gltf`, docs/gltf.md, "Import").
pub enum Subject {
    Rig(Box<Character>),
    Gltf(Box<GltfCharacter>),
}

impl Subject {
    /// Output frames of the clip (the selected ones).
    pub fn frame_count(&self) -> usize {
        match self {
            Subject::Rig(c) => c.frame_count(),
            Subject::Gltf(g) => g.frame_count(),
        }
    }

    /// Output frames per second.
    pub fn fps(&self) -> f64 {
        match self {
            Subject::Rig(c) => c.timing.fps,
            Subject::Gltf(g) => g.fps,
        }
    }

    /// The rigged character, which the weight views, the skeleton overlay and DQS need.
    pub fn rig(&self) -> Option<&Character> {
        match self {
            Subject::Rig(c) => Some(c),
            Subject::Gltf(_) => None,
        }
    }
}

/// The character and the user's state over it: everything a frame is drawn from, apart from the
/// GPU objects.
pub struct Scene {
    pub subject: Subject,
    pub look: Look,
    pub playback: Playback,
    pub camera: CameraOffset,
}

impl Scene {
    pub fn new(subject: Subject, look: Look, camera: CameraMode) -> Scene {
        Scene {
            playback: Playback::new(subject.frame_count()),
            camera: CameraOffset::new(camera),
            subject,
            look,
        }
    }
}

/// The look and what it was built from.
#[derive(Clone, Debug)]
pub struct Look {
    pub view: View,
    /// The bone of the weights view (an ASF bone name), chosen with `B`.
    pub bone: String,
    pub frame: FrameLook,
}

impl Look {
    pub fn new(view: View, frame: FrameLook, subject: &Subject) -> Look {
        let bone = match &view {
            View::Weights(bone) => bone.clone(),
            _ => weighted_bones(subject).first().cloned().unwrap_or_default(),
        };
        Look { view, bone, frame }
    }

    /// `V`: shaded, dominant, weights of the selected bone, truncation, shaded...
    pub fn next_view(&mut self) {
        self.view = match &self.view {
            View::Shaded => View::Dominant,
            View::Dominant => View::Weights(self.bone.clone()),
            View::Weights(_) => View::Truncation,
            View::Truncation => View::Shaded,
        };
        self.frame.legend = view_legend(&self.view);
    }

    /// `B`: the next bone that has weights; the weights view follows it.
    pub fn next_bone(&mut self, subject: &Subject) {
        let bones = weighted_bones(subject);
        if bones.is_empty() {
            return;
        }
        let next = bones
            .iter()
            .position(|b| *b == self.bone)
            .map_or(0, |i| (i + 1) % bones.len());
        self.bone = bones[next].clone();
        if let View::Weights(_) = self.view {
            self.view = View::Weights(self.bone.clone());
            self.frame.legend = view_legend(&self.view);
        }
    }

    /// `S`: none, skeleton, skeleton depth-tested.
    pub fn next_overlay(&mut self) {
        self.frame.overlay = match self.frame.overlay {
            Overlay::None => Overlay::Skeleton,
            Overlay::Skeleton => Overlay::SkeletonDepth,
            Overlay::SkeletonDepth => Overlay::None,
        };
    }

    /// `D`: LBS or DQS. Dual quaternions travel the `ubo-dynamic` way only, so switching to
    /// DQS from another upload path moves to it; the message says so.
    pub fn toggle_skinning(&mut self) -> Option<String> {
        self.frame.compare = None;
        self.frame.skinning = match self.frame.skinning {
            Skinning::Lbs => Skinning::Dqs,
            Skinning::Dqs => Skinning::Lbs,
        };
        if self.frame.upload.palette(self.frame.skinning).is_err() {
            let from = self.frame.upload;
            self.frame.upload = UploadPath::Palette(UploadStrategy::UboDynamic);
            return Some(format!(
                "DQS travels as ubo-dualquat: upload {from} -> {}",
                self.frame.upload
            ));
        }
        None
    }

    /// `C`: one panel, or LBS and DQS side by side (with `ubo-dynamic`, as `--compare`).
    pub fn toggle_compare(&mut self) {
        self.frame.compare = match self.frame.compare {
            Some(_) => None,
            None => {
                self.frame.skinning = Skinning::Lbs;
                self.frame.upload = UploadPath::Palette(UploadStrategy::UboDynamic);
                Some((Skinning::Dqs, ["LBS".to_string(), "DQS".to_string()]))
            }
        };
    }

    /// `U`: the next upload path that can carry the current skinning and that `supported`
    /// accepts (the device's support). Every path renders the same pixels: byte for byte, but
    /// `cpu-skinning`, within its documented tolerance (docs/profiling.md).
    pub fn next_upload(&mut self, supported: impl Fn(UploadPath) -> bool) {
        let all = UploadPath::ALL;
        let current = all
            .iter()
            .position(|p| *p == self.frame.upload)
            .unwrap_or(0);
        for step in 1..=all.len() {
            let candidate = all[(current + step) % all.len()];
            let carries = candidate.palette(self.frame.skinning).is_ok()
                && (self.frame.compare.is_none()
                    || candidate == UploadPath::Palette(UploadStrategy::UboDynamic));
            if carries && supported(candidate) {
                self.frame.upload = candidate;
                return;
            }
        }
    }

    pub fn skinning_name(&self) -> &'static str {
        match (&self.frame.compare, self.frame.skinning) {
            (Some(_), _) => "LBS | DQS",
            (None, Skinning::Lbs) => "LBS",
            (None, Skinning::Dqs) => "DQS",
        }
    }
}

/// The bones with a weight column, by ASF name, in bonedata order (none for a glTF character,
/// which has no weight views).
fn weighted_bones(subject: &Subject) -> Vec<String> {
    let Some(character) = subject.rig() else {
        return Vec::new();
    };
    let bones = &character.rig.skeleton().bones;
    character
        .rig
        .attachment_bones()
        .iter()
        .filter_map(|&k| bones.get(k).map(|b| b.name.clone()))
        .collect()
}

/// Where playback is: a position in output frames, advanced each presented frame.
#[derive(Clone, Copy, Debug)]
pub struct Playback {
    /// Output frames since the start, fractional at speeds other than 1.
    pub position: f64,
    pub speed: f64,
    pub paused: bool,
    pub frame_count: usize,
}

impl Playback {
    pub fn new(frame_count: usize) -> Playback {
        Playback {
            position: 0.0,
            speed: 1.0,
            paused: false,
            frame_count: frame_count.max(1),
        }
    }

    /// The output frame shown, looping over the clip.
    pub fn frame(&self) -> usize {
        (self.position.floor().max(0.0) as usize) % self.frame_count
    }

    /// Moves on by `frames` output frames (times the speed) unless paused.
    pub fn advance(&mut self, frames: f64) {
        if !self.paused {
            self.position += frames * self.speed;
        }
        self.position %= self.frame_count as f64;
    }

    /// `←`/`→`: one frame back or forward, paused or not.
    pub fn step(&mut self, by: i64) {
        let count = self.frame_count as i64;
        let frame = (self.frame() as i64 + by).rem_euclid(count);
        self.position = frame as f64;
    }

    /// `[`/`]`: halves or doubles the speed, within 1/8 to 8.
    pub fn scale_speed(&mut self, factor: f64) {
        self.speed = (self.speed * factor).clamp(0.125, 8.0);
    }
}

/// The user's changes to the framed camera: orbit angles, zoom and pan. All zero (and zoom 1),
/// the camera is exactly the one `render` frames, so the pixels are the same.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraOffset {
    pub yaw: f32,
    pub pitch: f32,
    pub zoom: f32,
    /// In units of the camera distance, along the view's right and up.
    pub pan: [f32; 2],
    pub mode: CameraMode,
}

impl CameraOffset {
    pub fn new(mode: CameraMode) -> CameraOffset {
        CameraOffset {
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
            pan: [0.0, 0.0],
            mode,
        }
    }

    fn is_identity(&self) -> bool {
        self.yaw == 0.0 && self.pitch == 0.0 && self.zoom == 1.0 && self.pan == [0.0, 0.0]
    }

    /// `camera` orbited around its target, zoomed and panned.
    pub fn apply(&self, camera: Camera) -> Camera {
        if self.is_identity() {
            return camera;
        }
        let offset = camera.eye - camera.target;
        let distance = offset.length();
        let right = camera.up.cross(offset).normalize_or_zero();
        // Pitch about the view's right axis, kept short of the poles; yaw about world up.
        let base_pitch = (offset.y / distance.max(1e-6)).asin();
        let pitch = (base_pitch + self.pitch).clamp(-1.5, 1.5) - base_pitch;
        let rotation =
            Quat::from_axis_angle(Vec3::Y, self.yaw) * Quat::from_axis_angle(right, pitch);
        let offset = rotation * offset * self.zoom;
        let right = rotation * right;
        let up = offset.cross(right).normalize_or_zero();
        let pan = (right * self.pan[0] + up * self.pan[1]) * distance * self.zoom;
        let scale = self.zoom.max(1e-3);
        Camera {
            eye: camera.target + pan + offset,
            target: camera.target + pan,
            near: camera.near * scale.min(1.0),
            far: camera.far * scale.max(1.0),
            ..camera
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{CameraOffset, Playback};
    use crate::render::camera::Camera;
    use crate::render::framing::CameraMode;
    use glam::Vec3;

    #[test]
    fn playback_loops_steps_and_pauses() {
        let mut p = Playback::new(4);
        p.advance(1.0);
        p.advance(1.0);
        assert_eq!(p.frame(), 2);
        p.paused = true;
        p.advance(1.0);
        assert_eq!(p.frame(), 2);
        p.step(3);
        assert_eq!(p.frame(), 1, "2 + 3 wraps to 1 in a 4-frame clip");
        p.step(-2);
        assert_eq!(p.frame(), 3);
        p.paused = false;
        p.scale_speed(0.5);
        p.advance(1.0);
        assert_eq!(p.frame(), 3, "3.5 is still frame 3");
        p.advance(1.0);
        assert_eq!(p.frame(), 0, "4.0 wraps to 0");
    }

    #[test]
    fn a_zero_offset_keeps_the_camera_and_a_half_turn_mirrors_the_eye() {
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 0.7,
            near: 0.1,
            far: 100.0,
        };
        let mut offset = CameraOffset::new(CameraMode::Fixed);
        assert_eq!(offset.apply(camera), camera);
        offset.yaw = std::f32::consts::PI;
        let turned = offset.apply(camera);
        assert!((turned.eye - Vec3::new(0.0, 0.0, -5.0)).length() < 1e-4);
        offset.yaw = 0.0;
        offset.zoom = 0.5;
        assert!((offset.apply(camera).eye - Vec3::new(0.0, 0.0, 2.5)).length() < 1e-5);
    }
}
