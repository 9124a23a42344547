//! The camera: a perspective view from a 3/4 front view, framed on a bounding box or placed by
//! the character's framing (`render::framing`).

use glam::{Mat4, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    pub near: f32,
    pub far: f32,
}

/// The vertical field of view of every framed camera (40°).
pub const FOV_Y: f32 = 40.0 * std::f32::consts::PI / 180.0;

/// The axes of the 3/4 front view (Y up, the subject facing +Z): 35° around Y from the front,
/// 15° above the target. `back` points from the target to the eye; `right` and `up` span the
/// image plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewAxes {
    pub right: Vec3,
    pub up: Vec3,
    pub back: Vec3,
}

impl ViewAxes {
    pub fn three_quarter() -> ViewAxes {
        let (yaw, pitch) = (35f32.to_radians(), 15f32.to_radians());
        let back = Vec3::new(
            yaw.sin() * pitch.cos(),
            pitch.sin(),
            yaw.cos() * pitch.cos(),
        );
        let right = Vec3::Y.cross(back).normalize();
        let up = back.cross(right);
        ViewAxes { right, up, back }
    }
}

impl Camera {
    /// Frames the box `[min, max]` from the 3/4 front view ([`ViewAxes::three_quarter`]),
    /// looking at the box centre. The distance is the smallest at which all 8 corners of the
    /// box fall inside the field of view (with a 6% margin): for a corner at view-space offset
    /// (x, y, z) from the centre, `d >= z + |x| / tan(fov_x / 2)` and
    /// `d >= z + |y| / tan(fov_y / 2)`.
    pub fn three_quarter(min: Vec3, max: Vec3, aspect: f32) -> Camera {
        let center = (min + max) * 0.5;
        let radius = ((max - min).length() * 0.5).max(1e-6);
        let ViewAxes { right, up, back } = ViewAxes::three_quarter();
        let tan_y = (FOV_Y * 0.5).tan();
        let tan_x = tan_y * aspect;
        let mut distance: f32 = 0.0;
        for corner in 0..8 {
            let p = Vec3::new(
                if corner & 1 == 0 { min.x } else { max.x },
                if corner & 2 == 0 { min.y } else { max.y },
                if corner & 4 == 0 { min.z } else { max.z },
            ) - center;
            // z: towards the camera along `back`.
            let (x, y, z) = (p.dot(right), p.dot(up), p.dot(back));
            distance = distance.max(z + x.abs() / tan_x).max(z + y.abs() / tan_y);
        }
        Camera::three_quarter_at(center, (distance * 1.06).max(radius * 0.1), radius)
    }

    /// The 3/4 front view of `target` from `distance`, for a scene within `radius` of the
    /// target.
    pub fn three_quarter_at(target: Vec3, distance: f32, radius: f32) -> Camera {
        Camera {
            eye: target + ViewAxes::three_quarter().back * distance,
            target,
            up: Vec3::Y,
            fov_y: FOV_Y,
            near: (distance - radius * 1.5).max(distance * 0.01),
            // Generous: the ground grid reaches well beyond the framed box.
            far: 4.0 * (distance + radius),
        }
    }

    /// The same view moved so that it looks at `target` (for `--camera follow`).
    pub fn looking_at(self, target: Vec3) -> Camera {
        let offset = target - self.target;
        Camera {
            eye: self.eye + offset,
            target,
            ..self
        }
    }

    /// `clip = view_proj * world`, with Vulkan's depth range 0..1 and Y pointing down in NDC.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let view = glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up);
        let proj =
            glam::camera::rh::proj::vulkan::perspective(self.fov_y, aspect, self.near, self.far);
        proj * view
    }
}
