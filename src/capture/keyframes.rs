//! Cameras found by hand in `mirage view`, written as a capture set
//! (docs/capture.md) so that `mirage capture` renders exactly those views.

use std::fmt::Write as _;
use std::path::Path;

use crate::scene::Camera;

/// The text of a capture set over `scene_file` with one camera path per
/// keyframe, each a single frame at that camera, at `size` and `bounces`.
///
/// Each keyframe is a path of its own (`{ keyframes = [k], frames = 1 }`):
/// one frame on one keyframe is that keyframe exactly, where a frame at the
/// end of a longer path is interpolated, which can move it by a rounding
/// step. Values are written with Rust's shortest round-trip formatting, so
/// they read back as the same floats. The camera's `up`, `near` and `far`
/// are the scene's, as capture sets always take them.
pub fn capture_set(scene_file: &Path, size: (u32, u32), bounces: u32, keys: &[Camera]) -> String {
    let mut text = String::new();
    let _ = writeln!(
        text,
        "# {} keyframe(s) recorded in `mirage view`; render them with\n\
         #   mirage capture THIS_FILE -o DIR\n\
         # Techniques changed in the viewer's panel are not recorded: the\n\
         # scene's own are used.\n",
        keys.len()
    );
    let _ = writeln!(text, "[defaults]\nsizes = [\"{}x{}\"]\n", size.0, size.1);
    let _ = writeln!(text, "[[scene]]");
    let _ = writeln!(
        text,
        "file = {}",
        toml::Value::String(scene_file.display().to_string())
    );
    let _ = writeln!(text, "bounces = [{bounces}]");
    let _ = writeln!(text, "cameras = [");
    for k in keys {
        let _ = writeln!(
            text,
            "  {{ keyframes = [{{ eye = {}, target = {}, fov_y = {:?} }}], frames = 1 }},",
            vec3(k.eye.to_array()),
            vec3(k.target.to_array()),
            k.fov_y
        );
    }
    text.push_str("]\n");
    text
}

fn vec3(v: [f32; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::set::{CameraPath, CaptureSet};
    use glam::Vec3;

    #[test]
    fn keyframes_read_back_as_the_same_cameras() {
        let dir = tempfile::tempdir().unwrap();
        let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/floor_mirror.toml");
        let keys = [
            Camera {
                eye: Vec3::new(0.1 + 0.2, -1.0 / 3.0, 7.000_001),
                target: Vec3::new(1e-7, 0.5, -2.25),
                up: Vec3::Y,
                fov_y: 47.123_45,
                near: 0.05,
                far: 200.0,
            },
            Camera {
                eye: Vec3::new(3.0, 2.0, 1.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y: 60.0,
                near: 0.05,
                far: 200.0,
            },
        ];
        let text = capture_set(&scene, (320, 180), 3, &keys);
        let set = CaptureSet::parse(&text, &dir.path().join("k.toml"), dir.path()).unwrap();
        let spec = &set.scenes[0];
        assert_eq!(spec.bounces, vec![Some(3)]);
        assert_eq!(spec.sizes, vec![Some((320, 180))]);
        assert_eq!(spec.cameras.len(), 2);
        for (path, k) in spec.cameras.iter().zip(&keys) {
            let CameraPath::Keyframes(frames, 1) = path else {
                panic!("{path:?}");
            };
            assert_eq!(frames[0].eye, k.eye);
            assert_eq!(frames[0].target, k.target);
            assert_eq!(frames[0].fov_y, Some(k.fov_y));
        }
    }

    #[test]
    fn odd_file_names_are_quoted() {
        let name = "a\"b\\c\n'd";
        let line = format!("file = {}", toml::Value::String(name.into()));
        let parsed: toml::Table = line.parse().unwrap();
        assert_eq!(parsed["file"].as_str(), Some(name));
    }
}
