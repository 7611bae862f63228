//! Camera controls of the viewer: orbit around the target, fly, zoom, reset,
//! and print the current camera as a `[camera]` block.

use glam::{Quat, Vec3};

use crate::scene::Camera;

/// The viewer's camera and how the user moves it.
pub struct Controls {
    /// The scene's own camera (what reset returns to).
    pub home: Camera,
    /// The camera now.
    pub camera: Camera,
    /// Movement speed of fly mode, scene units per second.
    pub speed: f32,
}

/// Radians of rotation per pixel of mouse movement.
const TURN_PER_PIXEL: f32 = 0.005;

impl Controls {
    /// Starts at `home`; flying covers the eye–target distance in about two seconds.
    pub fn new(home: Camera) -> Controls {
        let speed = (home.target - home.eye).length().max(0.1) * 0.5;
        Controls {
            home,
            camera: home,
            speed,
        }
    }

    /// Back to the scene's camera.
    pub fn reset(&mut self) {
        self.camera = self.home;
    }

    /// Orbits the eye around the target by a mouse drag of (dx, dy) pixels.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        let c = &mut self.camera;
        let offset = c.eye - c.target;
        let yaw = Quat::from_axis_angle(c.up.normalize(), -dx * TURN_PER_PIXEL);
        let right = offset.cross(c.up).normalize_or_zero();
        let pitched = Quat::from_axis_angle(right, -dy * TURN_PER_PIXEL) * offset;
        // Never tip over the pole: keep the view direction off the up axis.
        let offset = if pitched.normalize().dot(c.up.normalize()).abs() < 0.995 {
            pitched
        } else {
            offset
        };
        c.eye = c.target + yaw * offset;
    }

    /// Turns the view direction in place (fly mode) by a drag of (dx, dy) pixels.
    pub fn look(&mut self, dx: f32, dy: f32) {
        let c = &mut self.camera;
        let forward = c.target - c.eye;
        let right = forward.cross(c.up).normalize_or_zero();
        let yawed = Quat::from_axis_angle(c.up.normalize(), -dx * TURN_PER_PIXEL) * forward;
        let pitched = Quat::from_axis_angle(right, -dy * TURN_PER_PIXEL) * yawed;
        let dir = if pitched.normalize().dot(c.up.normalize()).abs() < 0.995 {
            pitched
        } else {
            yawed
        };
        c.target = c.eye + dir;
    }

    /// Moves eye and target together: `forward`, `right` and `up` in −1..=1, for `dt` seconds.
    pub fn fly(&mut self, forward: f32, right: f32, up: f32, dt: f32) {
        let c = &mut self.camera;
        let f = (c.target - c.eye).normalize_or_zero();
        let r = f.cross(c.up).normalize_or_zero();
        let step = (f * forward + r * right + c.up.normalize() * up) * self.speed * dt;
        c.eye += step;
        c.target += step;
    }

    /// Moves the eye towards (positive `steps`) or away from the target.
    pub fn zoom(&mut self, steps: f32) {
        let c = &mut self.camera;
        let offset = (c.eye - c.target) * 0.9f32.powf(steps);
        if offset.length() > c.near * 2.0 {
            c.eye = c.target + offset;
        }
    }

    /// The camera as a `[camera]` TOML block for a scene file.
    pub fn toml(&self) -> String {
        let c = &self.camera;
        let v = |v: Vec3| format!("[{:.4}, {:.4}, {:.4}]", v.x, v.y, v.z);
        format!(
            "[camera]\neye = {}\ntarget = {}\nup = {}\nfov_y = {}\nnear = {}\nfar = {}\n",
            v(c.eye),
            v(c.target),
            v(c.up),
            c.fov_y,
            c.near,
            c.far
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera {
            eye: Vec3::new(0.0, 1.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 45.0,
            near: 0.05,
            far: 100.0,
        }
    }

    #[test]
    fn orbit_keeps_the_distance_and_reset_returns_home() {
        let mut c = Controls::new(cam());
        let d = (c.camera.eye - c.camera.target).length();
        c.orbit(120.0, 30.0);
        assert!(((c.camera.eye - c.camera.target).length() - d).abs() < 1e-4);
        assert!(c.camera.eye != cam().eye);
        c.reset();
        assert_eq!(c.camera, cam());
    }

    #[test]
    fn zoom_and_fly_move_as_asked() {
        let mut c = Controls::new(cam());
        c.zoom(1.0);
        assert!((c.camera.eye - c.camera.target).length() < cam().eye.length());
        let before = c.camera;
        c.fly(1.0, 0.0, 0.0, 1.0);
        assert!(
            c.camera.eye.z < before.eye.z
                && (c.camera.target - c.camera.eye - (before.target - before.eye)).length() < 1e-5
        );
    }

    #[test]
    fn the_printed_block_is_a_valid_scene_camera() {
        let c = Controls::new(cam());
        let text = c.toml();
        let scene = crate::Scene::from_toml(
            &text,
            std::path::Path::new("cam.toml"),
            crate::scene::Files::disk("."),
        )
        .unwrap();
        assert!((scene.camera.eye - cam().eye).length() < 1e-3);
    }
}
