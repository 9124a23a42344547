//! The per-frame evaluator of a [`Character`]: forward kinematics, then the skinning matrices.

use glam::{DMat4, DVec3, Mat4};

use crate::rig::{GlobalPose, LocalPose};

use super::Character;

/// Evaluates output frames: FK, then the skinning matrices. A clone is a second evaluator with
/// its own scratch (`profiling::crowd` gives each of its threads one).
#[derive(Clone)]
pub struct Animator<'a> {
    character: &'a Character,
    local: LocalPose,
    pose: GlobalPose,
}

impl Animator<'_> {
    /// An evaluator with fresh scratch for `character`'s rig and motion.
    pub fn new(character: &Character) -> Animator<'_> {
        Animator {
            character,
            local: character.motion.new_local_pose(),
            pose: character.rig.new_pose(),
        }
    }

    /// Poses output frame `i` (FK) and returns the pose.
    pub fn pose(&mut self, i: usize) -> &GlobalPose {
        let c = self.character;
        c.motion.sample(i, &c.timing, &mut self.local);
        c.rig.pose(&self.local, &c.root, &mut self.pose);
        &self.pose
    }

    /// Poses the AMC frame with number `number` exactly (no resampling); `None` when the
    /// selected frames do not include it.
    pub fn pose_amc_frame(&mut self, number: u64) -> Option<&GlobalPose> {
        let c = self.character;
        let index = c.motion.frame_numbers().iter().position(|&n| n == number)?;
        c.motion.frame(index, &mut self.local);
        c.rig.pose(&self.local, &c.root, &mut self.pose);
        Some(&self.pose)
    }

    /// The skinning matrices of the last posed frame, f32 for the GPU.
    pub fn current_palette_f32(&self, palette: &mut [Mat4]) {
        self.character
            .rig
            .skinning_matrices_f32(&self.pose, palette);
    }

    /// The skinning matrices of the last posed frame, f64 for the CPU reference.
    pub fn current_palette_f64(&self, palette: &mut [DMat4]) {
        self.character.rig.skinning_matrices(&self.pose, palette);
    }

    /// The AMC frame number output frame `i` samples (fractional when interpolated).
    pub fn frame_number(&mut self, i: usize) -> f64 {
        let c = self.character;
        c.motion.sample(i, &c.timing, &mut self.local);
        self.local.frame
    }

    /// Fills `palette` with output frame `i`'s skinning matrices for the GPU.
    pub fn palette_f32(&mut self, i: usize, palette: &mut [Mat4]) {
        self.pose(i);
        self.current_palette_f32(palette);
    }

    /// The same in f64, for the CPU reference.
    pub fn palette_f64(&mut self, i: usize, palette: &mut [DMat4]) {
        self.pose(i);
        self.current_palette_f64(palette);
    }

    /// The last posed frame's global pose (the joint positions its palette comes from).
    pub fn current_pose(&self) -> &GlobalPose {
        &self.pose
    }

    /// The root's position at the last posed frame.
    pub fn root_position(&self) -> DVec3 {
        self.pose.ends.first().copied().unwrap_or(DVec3::ZERO)
    }
}
