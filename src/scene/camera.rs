//! The pinhole camera shared by the rasterizer and the reference tracer.

use glam::{Mat4, Vec3, Vec4};

/// A perspective camera (vertical field of view, aspect = width / height).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Up hint (not necessarily orthogonal to the view direction).
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y: f32,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
}

impl Camera {
    /// The camera's orthonormal basis: (right, up, forward).
    fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let forward = (self.target - self.eye).normalize();
        let right = forward.cross(self.up).normalize();
        (right, right.cross(forward), forward)
    }

    /// World to view: right-handed, the camera looks down -Z with +Y up.
    pub fn view(&self) -> Mat4 {
        let (s, u, f) = self.basis();
        Mat4::from_cols(
            Vec4::new(s.x, u.x, -f.x, 0.0),
            Vec4::new(s.y, u.y, -f.y, 0.0),
            Vec4::new(s.z, u.z, -f.z, 0.0),
            Vec4::new(-s.dot(self.eye), -u.dot(self.eye), f.dot(self.eye), 1.0),
        )
    }

    /// View to clip with Vulkan's [0, 1] depth range (near -> 0, far -> 1) and y
    /// up in NDC, which the renderer's negative-height viewport maps to the top
    /// of the image.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let t = (self.fov_y.to_radians() * 0.5).tan();
        let (n, f) = (self.near, self.far);
        Mat4::from_cols(
            Vec4::new(1.0 / (aspect * t), 0.0, 0.0, 0.0),
            Vec4::new(0.0, 1.0 / t, 0.0, 0.0),
            Vec4::new(0.0, 0.0, f / (n - f), -1.0),
            Vec4::new(0.0, 0.0, n * f / (n - f), 0.0),
        )
    }

    /// The world-space direction of the ray through pixel (`x`, `y`) sampled at
    /// (`px`, `py`) in pixels from the top-left corner, e.g. (x + 0.5, y + 0.5).
    pub fn ray_direction(&self, px: f32, py: f32, width: u32, height: u32) -> Vec3 {
        let (right, up, forward) = self.basis();
        let tan = (self.fov_y.to_radians() * 0.5).tan();
        let aspect = width as f32 / height as f32;
        let sx = (2.0 * px / width as f32 - 1.0) * tan * aspect;
        let sy = (1.0 - 2.0 * py / height as f32) * tan;
        (forward + right * sx + up * sy).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ray through a pixel centre must project back onto that pixel centre
    /// with the matrices the rasterizer uses (NDC y up = image top).
    #[test]
    fn rays_and_projection_agree() {
        let cam = Camera {
            eye: Vec3::new(1.0, 2.0, 5.0),
            target: Vec3::new(0.0, 0.5, 0.0),
            up: Vec3::Y,
            fov_y: 50.0,
            near: 0.1,
            far: 100.0,
        };
        let (w, h) = (64u32, 36u32);
        let clip = cam.projection(w as f32 / h as f32) * cam.view();
        for (px, py) in [(0.5, 0.5), (63.5, 0.5), (10.5, 20.5), (32.0, 18.0)] {
            let p = cam.eye + cam.ray_direction(px, py, w, h) * 3.0;
            let ndc = clip.project_point3(p);
            let sx = (ndc.x + 1.0) * 0.5 * w as f32;
            let sy = (1.0 - ndc.y) * 0.5 * h as f32;
            assert!(
                (sx - px).abs() < 1e-3 && (sy - py).abs() < 1e-3,
                "({px}, {py}) -> ({sx}, {sy})"
            );
        }
    }
}
