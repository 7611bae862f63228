//! The pinhole camera shared by the rasterizer and the reference tracer.

use glam::{Mat4, Vec3, Vec4};

use super::validate::{beyond_reach, MAX_DEPTH_RATIO, MIN_FOV_Y};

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
    /// Checks what either renderer needs of a camera: points within reach
    /// of 32-bit floats, a view direction, an up hint not along it, a field
    /// of view and a depth range the depth buffer can resolve. On failure,
    /// the key (`eye`, `up`, `fov_y`, ...) and why.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let vectors = [("eye", self.eye), ("target", self.target), ("up", self.up)];
        let scalars = [
            ("fov_y", self.fov_y),
            ("near", self.near),
            ("far", self.far),
        ];
        if let Some((key, v)) = vectors.iter().find(|(_, v)| !v.is_finite()) {
            return Err((key, format!("{v} is not finite")));
        }
        if let Some((key, v)) = scalars.iter().find(|(_, v)| !v.is_finite()) {
            return Err((key, format!("{v} is not a finite number")));
        }
        for (key, p) in [("eye", self.eye), ("target", self.target)] {
            if let Some(why) = beyond_reach(p) {
                return Err((key, why));
            }
        }
        let view = self.target - self.eye;
        if view.length() < 1e-6 {
            return Err((
                "target",
                "equals camera.eye: the view direction is undefined".into(),
            ));
        }
        if self.up.length() < 1e-6 {
            return Err(("up", "has zero length".into()));
        }
        if view.normalize().cross(self.unit_up()).length() < 1e-4 {
            return Err((
                "up",
                "is parallel to the view direction (target - eye)".into(),
            ));
        }
        let (fov_y, near, far) = (self.fov_y, self.near, self.far);
        if !(fov_y > 0.0 && fov_y < 180.0) {
            return Err((
                "fov_y",
                format!("{fov_y} must be between 0 and 180 degrees (exclusive)"),
            ));
        }
        if near <= 0.0 {
            return Err(("near", format!("{near} must be greater than 0")));
        }
        if far <= near {
            return Err((
                "far",
                format!("{far} must be greater than camera.near ({near})"),
            ));
        }
        if fov_y < MIN_FOV_Y {
            return Err((
                "fov_y",
                format!("{fov_y} is below {MIN_FOV_Y} degrees: a view that narrow is beyond 32-bit float precision"),
            ));
        }
        if far / near > MAX_DEPTH_RATIO {
            return Err((
                "near",
                format!(
                    "{near} is too small for camera.far = {far}: far / near may be at most {MAX_DEPTH_RATIO:e}, \
                     beyond which a 32-bit depth buffer cannot tell a mirror from what is behind it"
                ),
            ));
        }
        Ok(())
    }

    /// `up` at unit length; scaled first where its length would overflow
    /// (an up of 1e38), else exactly as it always was.
    fn unit_up(&self) -> Vec3 {
        if self.up.length().is_finite() {
            self.up.normalize()
        } else {
            (self.up / self.up.abs().max_element()).normalize()
        }
    }

    /// The camera's orthonormal basis: (right, up, forward).
    fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let forward = (self.target - self.eye).normalize();
        let up = if self.up.length().is_finite() {
            self.up
        } else {
            self.unit_up()
        };
        let right = forward.cross(up).normalize();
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

    /// An up hint of any finite size is a direction: 1e38 overflowed its
    /// own length, which made it "parallel to the view" and the basis NaN.
    #[test]
    fn a_huge_up_is_only_a_direction() {
        let base = Camera {
            eye: Vec3::new(0.0, 1.0, 4.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 50.0,
            near: 0.1,
            far: 100.0,
        };
        let huge = Camera {
            up: Vec3::new(0.0, 1e38, 0.0),
            ..base
        };
        assert_eq!(huge.check(), Ok(()));
        assert_eq!(huge.view(), base.view());
        let parallel = Camera {
            up: Vec3::new(0.0, -2.5e37, -1e38),
            ..base
        };
        assert_eq!(parallel.check().unwrap_err().0, "up");
    }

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
