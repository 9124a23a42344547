//! The retarget choices and the root's placement: plain data that adaptation (`adapt.rs`)
//! produces and forward kinematics (`fk.rs`) consumes (docs/math.md §4 and §6). Its
//! constructors from a rig live in `adapt.rs`, beside the adaptation that defines `P[0]`, `s`
//! and `h`.

use glam::DVec3;

/// How the capture's rotations drive the fitted skeleton (`--retarget`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Retarget {
    /// docs/math.md §4.2: each bone takes the fitted direction and length, its axis frame turns
    /// with it (`C := A C`), so the local rotations keep their meaning and every rest-pose
    /// difference between the mesh and the capture stays in the motion.
    Seed,
    /// The capture's absolute bone orientations with the fitted lengths; the skinning
    /// matrices first turn the fitted rest pose onto the ASF's (`A_k^T`).
    Absolute,
    /// `Seed` when the adaptation's largest bone turn is at most [`AUTO_SEED_MAX_DEGREES`]
    /// (where the two agree closely), `Absolute` otherwise (docs/math.md §4.4). The rig
    /// records the method taken ([`crate::rig::Rig::retarget`]) and that auto took it.
    Auto,
}

/// The largest bone turn (degrees) at which `Retarget::Auto` takes the seed method: beyond it
/// the seed method carries a visible rest-pose difference into every frame (arms crossed or
/// twisted behind the back), and `pose` and `render` suggest `--retarget absolute`.
pub const AUTO_SEED_MAX_DEGREES: f64 = 15.0;

/// `--root-motion`: whether the root travels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RootMotion {
    /// The root follows the capture (scaled by `s`).
    #[default]
    Full,
    /// x and z stay at the rest root; only the height follows the capture.
    InPlace,
}

/// Where the root goes each frame (docs/math.md eq. (11)):
/// `p_root(t) = origin + s (r(t) - ref)`, with `r(t)` = ASF `position` + AMC root translation.
/// For an adapted rig `origin = P[0]` and `ref = (r_x(first frame), h, r_z(first frame))`, so
/// the character starts where the mesh stands with its feet on the mesh's floor; for an
/// unadapted rig the root is simply `r(t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootPlacement {
    pub origin: DVec3,
    pub scale: f64,
    pub reference: DVec3,
    /// The ASF `:root position`, added to the AMC translation.
    pub asf_position: DVec3,
    pub mode: RootMotion,
}

impl RootPlacement {
    /// `p_root` for an AMC root translation.
    pub fn root_position(&self, translation: DVec3) -> DVec3 {
        let r = self.asf_position + translation;
        let p = self.origin + self.scale * (r - self.reference);
        match self.mode {
            RootMotion::Full => p,
            RootMotion::InPlace => DVec3::new(self.origin.x, p.y, self.origin.z),
        }
    }

    /// The height the capture's floor (y = 0) maps to: `origin.y - s ref.y`, i.e.
    /// `P[0].y - s h` for an adapted rig and 0 for an unadapted one. The ground is drawn here.
    pub fn floor_height(&self) -> f64 {
        self.origin.y + self.scale * (0.0 - self.reference.y)
    }
}
