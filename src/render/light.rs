//! The directional light's view for its shadow map (docs/architecture.md, "Shadows"): an
//! orthographic box along the light around the character, fitted per frame from the posed
//! joints, so that it is a function of the frame alone (never of the clock or of which frames a
//! run renders).
//!
//! For a frame with joints J and a character of height h (its joints' box over the clip):
//! - the box of J has centre c and half diagonal e; the caster sphere has radius
//!   `r = max(e + 0.2 h, 0.9 h)`, so the whole skin (which reaches beyond the joints by less
//!   than 0.2 h: the top of the head, the fingertips) is inside, and the radius only changes
//!   when a pose spreads further than a standing body's;
//! - the light looks along `-l` (l the unit vector towards the light, `scene::LIGHT_TOWARDS`)
//!   from `c + l r`; its view spans `[-r, r]` across, so the map's texel is `2r / size`;
//! - c is snapped to whole texels across the light's view, so that the texel grid stays fixed
//!   in the world while the character moves and the shadow's edges do not shimmer;
//! - depth runs from the eye (0) to where the floor plane is, under the farthest corner of the
//!   view, plus the sphere's diameter, so the ground the shadow falls on is inside the range.

use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Mat4, Vec3, Vec4};

use super::scene::LIGHT_TOWARDS;

/// Texels along each side of the shadow map.
pub const SHADOW_MAP_SIZE: u32 = 1024;

/// Descriptor set 2 of the shadow-receiving pipelines, mirrors of `shaders/shadow.glsl`'s
/// defines (`tests/shader_layout.rs` checks them): the map and the light's uniforms.
pub const SHADOW_SET: u32 = 2;
pub const SHADOW_MAP_BINDING: u32 = 0;
pub const SHADOW_LIGHT_BINDING: u32 = 1;

/// The `ShadowLight` block of `shaders/shadow.glsl` (std140).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ShadowUniforms {
    pub view_proj: Mat4,
    /// x: one texel in uv units (1 / size); y: one texel in world units (span / size).
    pub texel: Vec4,
}

impl ShadowUniforms {
    /// The uniforms of `view` for a map of `size` texels.
    pub fn new(view: &LightView, size: u32) -> ShadowUniforms {
        let size = size.max(1) as f32;
        ShadowUniforms {
            view_proj: view.view_proj,
            texel: Vec4::new(1.0 / size, view.span / size, 0.0, 0.0),
        }
    }
}

/// The margin the skin reaches beyond the joints, in character heights.
const SKIN_MARGIN: f32 = 0.2;
/// The smallest caster radius, in character heights: a standing body with its arms spread.
const MIN_RADIUS: f32 = 0.9;

/// Where the light's shadow map looks for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightView {
    /// `light clip = view_proj * world`: orthographic, Vulkan's depth 0..1 and Y down.
    pub view_proj: Mat4,
    /// The width of the square the view spans, world units (the map's size in texels divides it).
    pub span: f32,
}

impl LightView {
    /// The view of a light towards `towards` that holds a sphere of `radius` about `centre`
    /// and the floor at height `floor` below it, its centre snapped to the texels of a map of
    /// `map_size` texels.
    pub fn fit(towards: Vec3, centre: Vec3, radius: f32, floor: f32, map_size: u32) -> LightView {
        let l = towards.normalize();
        let radius = radius.max(1e-4);
        let span = 2.0 * radius;
        // Any up vector not along the light will do; world Y unless the light is overhead.
        let up = if l.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
        let right = up.cross(l).normalize();
        let up = l.cross(right);
        let texel = span / map_size.max(1) as f32;
        let snap = |v: f32| (v / texel).round() * texel;
        let centre =
            right * snap(centre.dot(right)) + up * snap(centre.dot(up)) + l * centre.dot(l);
        let eye = centre + l * radius;
        // The floor under the view's lowest corner: the eye's height above the floor, plus the
        // view's half diagonal sloping along the light, over the light's climb.
        let climb = l.y.abs().max(0.05);
        let reach = ((eye.y - floor).max(0.0) + radius * std::f32::consts::SQRT_2) / climb;
        let far = reach + span;
        let view = glam::camera::rh::view::look_to_mat4(eye, -l, up);
        let proj = glam::camera::rh::proj::vulkan::orthographic(
            -radius, radius, -radius, radius, 0.0, far,
        );
        LightView {
            view_proj: proj * view,
            span,
        }
    }
}

impl LightView {
    /// The key light's view of everything inside the box `min..max` standing on its bottom
    /// (`min.y`): for scenes with no character's joints to fit, such as the benchmark's grid of
    /// instances.
    pub fn around(min: Vec3, max: Vec3) -> LightView {
        let radius = (max - min).length() * 0.5;
        LightView::fit(
            LIGHT_TOWARDS,
            (min + max) * 0.5,
            radius,
            min.y,
            SHADOW_MAP_SIZE,
        )
    }
}

impl Default for LightView {
    /// A light over a unit sphere at the origin standing on y = 0 (for callers with no
    /// character to fit, e.g. a benchmark that draws no ground).
    fn default() -> Self {
        LightView::fit(LIGHT_TOWARDS, Vec3::ZERO, 1.0, 0.0, SHADOW_MAP_SIZE)
    }
}

/// The per-run constants of a character's light views: its height and its floor
/// (`Framing::light`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightFit {
    height: f32,
    floor: f32,
}

impl LightFit {
    /// The fit for a character `height` tall (its joints' box over the clip) standing on the
    /// floor at `floor`.
    pub fn new(height: f32, floor: f32) -> LightFit {
        LightFit {
            height: height.max(1e-3),
            floor,
        }
    }

    /// The light's view of the frame whose joints are `joints`.
    pub fn view(&self, joints: &[DVec3]) -> LightView {
        let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for j in joints {
            min = min.min(j.as_vec3());
            max = max.max(j.as_vec3());
        }
        let (centre, half_diagonal) = if joints.is_empty() {
            (Vec3::ZERO, 0.0)
        } else {
            ((min + max) * 0.5, (max - min).length() * 0.5)
        };
        let radius = (half_diagonal + SKIN_MARGIN * self.height).max(MIN_RADIUS * self.height);
        LightView::fit(LIGHT_TOWARDS, centre, radius, self.floor, SHADOW_MAP_SIZE)
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Vec4Swizzles};

    use super::{LightFit, LightView, Vec3};

    fn clip(view: &LightView, p: Vec3) -> Vec3 {
        (view.view_proj * p.extend(1.0)).xyz()
    }

    #[test]
    fn the_sphere_fits_across_and_in_depth() {
        let towards = Vec3::new(0.4, 0.8, 0.45);
        let (centre, radius) = (Vec3::new(1.0, 0.9, -2.0), 0.8);
        let view = LightView::fit(towards, centre, radius, 0.0, 2048);
        let l = towards.normalize();
        let right = Vec3::Y.cross(l).normalize();
        let up = l.cross(right);
        for offset in [right, -right, up, -up, l, -l] {
            let c = clip(&view, centre + offset * radius * 0.999);
            assert!(
                c.x.abs() <= 1.0 + 1e-3 && c.y.abs() <= 1.0 + 1e-3,
                "{offset}: {c}"
            );
            assert!((0.0..=1.0).contains(&c.z), "{offset}: depth {}", c.z);
        }
        // The point nearest the light is at depth ~0 (the eye sits one radius out).
        assert!(clip(&view, centre + l * radius).z.abs() < 1e-4);
        assert_eq!(view.span, 2.0 * radius);
    }

    #[test]
    fn depth_grows_away_from_the_light_and_reaches_the_floor_below() {
        let towards = Vec3::new(0.4, 0.8, 0.45);
        let view = LightView::fit(towards, Vec3::new(0.0, 1.0, 0.0), 1.0, 0.0, 1024);
        let l = towards.normalize();
        let near = clip(&view, Vec3::new(0.0, 1.0, 0.0) + l * 0.5).z;
        let far = clip(&view, Vec3::new(0.0, 1.0, 0.0) - l * 0.5).z;
        assert!(near < far);
        // Where the light's ray through the centre meets the floor (y = 0): t = 1 / l.y.
        let shadow_of_centre = Vec3::new(0.0, 1.0, 0.0) - l / l.y;
        let c = clip(&view, shadow_of_centre);
        // Within the half texel (1 / 1024 in clip units) the centre may have been snapped by.
        assert!(
            c.x.abs() <= 1.01 / 1024.0 && c.y.abs() <= 1.01 / 1024.0,
            "{c}"
        );
        assert!(
            c.z > 0.0 && c.z < 1.0,
            "the floor under the sphere is in range: {}",
            c.z
        );
    }

    #[test]
    fn a_pose_and_the_skin_around_its_joints_fall_inside_the_map() {
        // A 1.7-unit figure, arms spread 1.6 units, standing on y = 0.1.
        let joints = [
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 1.7, 0.1),
            DVec3::new(-0.8, 1.4, 0.0),
            DVec3::new(0.8, 1.4, 0.0),
            DVec3::new(-0.1, 0.1, 0.2),
            DVec3::new(0.1, 0.1, -0.2),
        ];
        let fit = LightFit::new(1.6, 0.1);
        let view = fit.view(&joints);
        // The skin reaches 0.2 heights (0.32 units) beyond a joint in any direction.
        for j in joints {
            for d in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
                let c = clip(&view, j.as_vec3() + d * 0.32);
                assert!(c.x.abs() < 1.0 && c.y.abs() < 1.0, "{j} + {d}: {c}");
                assert!((0.0..1.0).contains(&c.z), "{j} + {d}: depth {}", c.z);
            }
        }
        assert!(
            view.span >= 2.0 * 0.9 * 1.6 - 1e-5,
            "at least 0.9 heights of radius"
        );
    }

    #[test]
    fn the_centre_snaps_to_whole_texels_across_the_light() {
        // However far the centre moves across the view, the world moves by whole texels in the
        // map: a fixed point's position changes by an integer number of texels.
        let towards = Vec3::new(0.4, 0.8, 0.45);
        let l = towards.normalize();
        let right = Vec3::Y.cross(l).normalize();
        let (radius, size) = (1.0, 1000);
        let texel = 2.0 * radius / size as f32;
        let base = Vec3::new(0.3, 1.0, 0.2);
        let a = LightView::fit(towards, base, radius, 0.0, size);
        let b = LightView::fit(towards, base + right * texel * 0.3, radius, 0.0, size);
        let c = LightView::fit(towards, base + right * texel * 5.0, radius, 0.0, size);
        let p = Vec3::new(0.1, 0.2, 0.3);
        let (pa, pb, pc) = (clip(&a, p), clip(&b, p), clip(&c, p));
        // One texel is 2 / size in clip units.
        let whole = |u: f32| {
            let texels = u / (2.0 / size as f32);
            (texels - texels.round()).abs() < 0.01
        };
        assert!(whole(pa.x - pb.x) && whole(pa.y - pb.y), "{pa} vs {pb}");
        assert!(whole(pa.x - pc.x) && whole(pa.y - pc.y), "{pa} vs {pc}");
        assert!(
            (pa.x - pc.x).abs() > 4.0 / size as f32,
            "the view moved with the centre"
        );
    }
}
