//! A glTF character driven by a capture of another skeleton (docs/gltf.md, "Driven by a
//! capture"; docs/math.md §11.7): `render --gltf FILE --asf S.asf --amc M.amc`. The skin's
//! joints follow the clip by [`GltfDrive`]; the figure's palette is then `G_node * IBM` of the
//! driven node matrices, as for the file's own clips, so the renderer, framing and palette
//! paths are the same.

use std::path::Path;

use glam::DMat4;

use crate::formats::gltf::{Figure, GltfAsset, Pose};
use crate::rig::correspondence::Found;
use crate::rig::gltf_target::{GltfDrive, GltfTarget};
use crate::rig::plant::Feet;
use crate::rig::{Motion, RootMotion, RootPlacement, Skeleton, Timing};

use super::error::RenderResult;

/// The capture that drives a glTF character in place of its own clips.
#[derive(Clone, Debug)]
pub struct CaptureDrive {
    pub drive: GltfDrive,
    pub motion: Motion,
    pub root: RootPlacement,
    /// The capture's frame rate and the output rate.
    pub timing: Timing,
}

impl CaptureDrive {
    /// `motion` of `skeleton` driving the skin of `asset` at `timing`, the correspondence
    /// inferred or read from `map` (its text and path, the `--joint-map` format), the feet
    /// planted as on any rig driven across skeletons (docs/math.md §11.5) unless `feet` frees
    /// them; the floor is the lowest rest joint.
    pub fn new(
        asset: &GltfAsset,
        skeleton: &Skeleton,
        motion: Motion,
        map: Option<(&str, &Path)>,
        root_motion: RootMotion,
        timing: Timing,
        feet: Feet,
    ) -> RenderResult<CaptureDrive> {
        let target = GltfTarget::from_asset(asset)?;
        let mut drive = GltfDrive::new(skeleton, target, &asset.path, map)?;
        let root = RootPlacement::new(&drive.rig, &motion, root_motion);
        drive.rig.plan_feet(&motion, timing.source_fps, feet, None);
        Ok(CaptureDrive {
            drive,
            motion,
            root,
            timing,
        })
    }

    /// Output frames at the character's rate, from the motion's first selected frame.
    pub fn frames(&self) -> usize {
        self.motion.sample_count(&self.timing)
    }

    /// The capture's one-line report: what drives the skin and how the joints correspond.
    pub fn summary(&self) -> String {
        let c = &self.drive.correspondence;
        let count = |how| c.found.iter().filter(|f| **f == how).count();
        let placed = self.drive.target.attached.iter().filter(|a| **a).count();
        format!(
            "retarget: the glTF skin ({} joints driven, {} left at rest) follows {}: each matched bone takes the clip's global rotation (docs/math.md §11), root travel scaled by the legs, s = {:.6}; correspondence: {} by names, {} by geometry, {} from --joint-map, {} unmatched; {} joint(s) outside the pelvis' subtree continue the chain they hang beside",
            self.drive.target.tree.len(),
            self.drive.target.left_out.len(),
            self.motion.path.display(),
            self.drive.rig.scale(),
            count(Some(Found::Names)),
            count(Some(Found::Geometry)),
            count(Some(Found::JointMap)),
            count(None),
            placed,
        )
    }

    /// The motion's length in seconds.
    pub fn duration(&self) -> f64 {
        (self.motion.len() - 1) as f64 / self.timing.source_fps
    }

    /// The node matrices of `asset` at `t` seconds from the motion's first selected frame
    /// into `pose`.
    pub fn pose_at(&self, asset: &GltfAsset, t: f64, pose: &mut Pose) {
        let mut local = self.motion.new_local_pose();
        self.motion
            .sample_at(t * self.timing.source_fps, &mut local);
        let mut global = self.drive.rig.new_pose();
        self.drive.rig.pose(&local, &self.root, &mut global);
        self.drive.node_globals(asset, &global, pose);
    }
}

/// The palette of `figure` at `t` through `capture` (`GltfCharacter::palette_at`'s driven
/// branch).
pub(super) fn capture_palette(
    asset: &GltfAsset,
    figure: &Figure,
    capture: &CaptureDrive,
    t: f64,
    pose: &mut Pose,
    palette: &mut [DMat4],
) {
    capture.pose_at(asset, t, pose);
    figure.palette(pose, palette);
}
