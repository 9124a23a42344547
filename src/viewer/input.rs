//! The mouse: left-drag orbits, right-drag pans, the wheel zooms (`controls::CONTROLS`). The
//! keys go through `controls::key_action`.

use winit::dpi::PhysicalPosition;
use winit::event::{ElementState, MouseButton, MouseScrollDelta};

use super::state::CameraOffset;

/// Radians of orbit per pixel dragged.
const ORBIT_PER_PIXEL: f32 = 0.01;
/// The zoom factor per wheel line (towards the target); pixel deltas count 50 pixels a line.
const ZOOM_PER_LINE: f32 = 0.9;
const PIXELS_PER_LINE: f64 = 50.0;

/// The pointer and the drag in progress.
#[derive(Debug, Default)]
pub struct Mouse {
    /// The button held and where the cursor was at the last move.
    drag: Option<(MouseButton, PhysicalPosition<f64>)>,
    cursor: PhysicalPosition<f64>,
}

impl Mouse {
    /// A press of the left or right button starts a drag from the cursor; anything else ends it.
    pub fn button(&mut self, state: ElementState, button: MouseButton) {
        self.drag = (state == ElementState::Pressed
            && matches!(button, MouseButton::Left | MouseButton::Right))
        .then_some((button, self.cursor));
    }

    /// Moves the cursor; while dragging, orbits (left) or pans (right) `camera`, a pan of
    /// `height` pixels being one camera distance.
    pub fn moved(
        &mut self,
        position: PhysicalPosition<f64>,
        camera: &mut CameraOffset,
        height: f32,
    ) {
        self.cursor = position;
        if let Some((button, from)) = self.drag {
            let (dx, dy) = ((position.x - from.x) as f32, (position.y - from.y) as f32);
            match button {
                MouseButton::Left => {
                    camera.yaw -= dx * ORBIT_PER_PIXEL;
                    camera.pitch += dy * ORBIT_PER_PIXEL;
                }
                _ => {
                    camera.pan[0] -= dx / height;
                    camera.pan[1] += dy / height;
                }
            }
            self.drag = Some((button, position));
        }
    }

    /// Zooms `camera` by the wheel's lines, within 1/20 to 20.
    pub fn wheel(delta: MouseScrollDelta, camera: &mut CameraOffset) {
        let lines = match delta {
            MouseScrollDelta::LineDelta(_, y) => y,
            MouseScrollDelta::PixelDelta(p) => (p.y / PIXELS_PER_LINE) as f32,
        };
        camera.zoom = (camera.zoom * ZOOM_PER_LINE.powf(lines)).clamp(0.05, 20.0);
    }
}

#[cfg(test)]
mod tests {
    use super::Mouse;
    use crate::render::framing::CameraMode;
    use crate::viewer::state::CameraOffset;
    use winit::dpi::PhysicalPosition;
    use winit::event::{ElementState, MouseButton, MouseScrollDelta};

    #[test]
    fn a_left_drag_orbits_a_right_drag_pans_and_a_release_stops() {
        let mut camera = CameraOffset::new(CameraMode::Fixed);
        let mut mouse = Mouse::default();
        mouse.moved(PhysicalPosition::new(10.0, 10.0), &mut camera, 100.0);
        assert_eq!(
            camera,
            CameraOffset::new(CameraMode::Fixed),
            "no button: no change"
        );
        mouse.button(ElementState::Pressed, MouseButton::Left);
        mouse.moved(PhysicalPosition::new(60.0, 30.0), &mut camera, 100.0);
        // 50 px right, 20 px down at 0.01 rad per pixel.
        assert!((camera.yaw + 0.5).abs() < 1e-6 && (camera.pitch - 0.2).abs() < 1e-6);
        mouse.button(ElementState::Released, MouseButton::Left);
        mouse.button(ElementState::Pressed, MouseButton::Right);
        mouse.moved(PhysicalPosition::new(85.0, 30.0), &mut camera, 100.0);
        // 25 px of a 100 px window: a quarter of the camera distance, to the left.
        assert_eq!(camera.pan, [-0.25, 0.0]);
        mouse.button(ElementState::Released, MouseButton::Right);
        mouse.moved(PhysicalPosition::new(0.0, 0.0), &mut camera, 100.0);
        assert_eq!(camera.pan, [-0.25, 0.0]);
        // Two lines in: 0.9 squared.
        Mouse::wheel(MouseScrollDelta::LineDelta(0.0, 2.0), &mut camera);
        assert!((camera.zoom - 0.81).abs() < 1e-6);
    }
}
