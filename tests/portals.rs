//! Portals that are a range of an object's triangles: one face of a cube used
//! as a mirror must render like the same face as a planar object of its own.

mod common;

use std::fmt::Write as _;
use std::path::Path;

use common::gpu;
use image::RgbImage;
use mirage::compare::{compare, Metrics};
use mirage::scene::ReflectTechnique;
use mirage::{Renderer, Scene};

/// The faces of a unit cube centred at the origin: (normal, corners
/// counter-clockwise seen from outside). +Z comes last.
const FACES: [([f32; 3], [[f32; 3]; 4]); 6] = [
    (
        [1.0, 0.0, 0.0],
        [
            [0.5, -0.5, 0.5],
            [0.5, -0.5, -0.5],
            [0.5, 0.5, -0.5],
            [0.5, 0.5, 0.5],
        ],
    ),
    (
        [-1.0, 0.0, 0.0],
        [
            [-0.5, -0.5, -0.5],
            [-0.5, -0.5, 0.5],
            [-0.5, 0.5, 0.5],
            [-0.5, 0.5, -0.5],
        ],
    ),
    (
        [0.0, 1.0, 0.0],
        [
            [-0.5, 0.5, 0.5],
            [0.5, 0.5, 0.5],
            [0.5, 0.5, -0.5],
            [-0.5, 0.5, -0.5],
        ],
    ),
    (
        [0.0, -1.0, 0.0],
        [
            [-0.5, -0.5, -0.5],
            [0.5, -0.5, -0.5],
            [0.5, -0.5, 0.5],
            [-0.5, -0.5, 0.5],
        ],
    ),
    (
        [0.0, 0.0, -1.0],
        [
            [0.5, -0.5, -0.5],
            [-0.5, -0.5, -0.5],
            [-0.5, 0.5, -0.5],
            [0.5, 0.5, -0.5],
        ],
    ),
    (
        [0.0, 0.0, 1.0],
        [
            [-0.5, -0.5, 0.5],
            [0.5, -0.5, 0.5],
            [0.5, 0.5, 0.5],
            [-0.5, 0.5, 0.5],
        ],
    ),
];

/// An OBJ of `faces`, flat normals, two triangles per face in face order.
fn obj(faces: &[([f32; 3], [[f32; 3]; 4])]) -> String {
    let mut out = String::new();
    for (f, (n, corners)) in faces.iter().enumerate() {
        for c in corners {
            writeln!(out, "v {} {} {}", c[0], c[1], c[2]).unwrap();
        }
        writeln!(out, "vn {} {} {}", n[0], n[1], n[2]).unwrap();
        let (b, n) = (4 * f + 1, f + 1);
        writeln!(out, "f {b}//{n} {}//{n} {}//{n}", b + 1, b + 2).unwrap();
        writeln!(out, "f {b}//{n} {}//{n} {}//{n}", b + 2, b + 3).unwrap();
    }
    out
}

const COMMON: &str = r#"
[render]
width = 320
height = 180
background = [0.05, 0.06, 0.09]
ambient = [0.06, 0.06, 0.06]
bounces = 1

[camera]
eye = [1.4, 1.6, 3.2]
target = [0.0, 0.9, 0.0]
fov_y = 45.0

[[light]]
type = "point"
position = [2.0, 4.0, 3.0]
intensity = 0.9

[materials.chrome]
diffuse = [0.05, 0.05, 0.06]
specular = [0.3, 0.3, 0.3]
shininess = 60.0
reflectance = [0.8, 0.8, 0.8]

[materials.red]
diffuse = [0.8, 0.15, 0.1]

[materials.floor]
diffuse = [0.5, 0.55, 0.5]

[[object]]
name = "floor"
primitive = "plane"
material = "floor"
scale = [6.0, 1.0, 6.0]

[[object]]
name = "ball in front of the face"
primitive = "sphere"
material = "red"
translate = [-0.6, 0.5, 1.6]
scale = 0.6
"#;

/// The block at x, y, z = 0, 1, 0 with the given mesh; `mirror` makes it a
/// planar reflector in the scene file.
fn block(mesh: &str, mirror: bool) -> String {
    let reflect = if mirror { "[object.reflect]\n" } else { "" };
    format!(
        "\n[[object]]\nmesh = \"{mesh}\"\nmaterial = \"chrome\"\ntranslate = [0.0, 1.0, 0.0]\nscale = 1.2\n{reflect}"
    )
}

fn render(scene: &Scene, triangle_mirror: bool) -> Option<RgbImage> {
    let ctx = gpu()?;
    let counts = ctx.validation();
    let image = {
        let mut renderer = Renderer::with_context(ctx, scene).unwrap();
        if triangle_mirror {
            // Object 2 is the whole cube; its last two triangles are the +Z face.
            renderer
                .add_triangle_mirror(scene, 2, 10..12, ReflectTechnique::Stencil)
                .unwrap();
        }
        renderer.render().unwrap()
    };
    assert_eq!(counts.total(), 0, "validation messages");
    Some(image)
}

fn load(dir: &Path, name: &str, text: String) -> Scene {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_cube_face_as_a_triangle_range_portal_renders_like_a_planar_object() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cube.obj"), obj(&FACES)).unwrap();
    std::fs::write(dir.path().join("five.obj"), obj(&FACES[..5])).unwrap();
    std::fs::write(dir.path().join("face.obj"), obj(&FACES[5..])).unwrap();
    let whole = load(
        dir.path(),
        "whole.toml",
        format!("{COMMON}{}", block("cube.obj", false)),
    );
    let split = load(
        dir.path(),
        "split.toml",
        format!(
            "{COMMON}{}{}",
            block("five.obj", false),
            block("face.obj", true)
        ),
    );
    let Some(portal) = render(&whole, true) else {
        return;
    };
    let planar = render(&split, false).unwrap();
    let plain = render(&whole, false).unwrap();
    let same: Metrics = compare(&planar, &portal).unwrap();
    eprintln!("triangle-range portal vs planar object: {same}");
    assert!(
        same.max_delta <= 1,
        "the triangle-range portal differs from the planar object: {same}"
    );
    // The face really reflects: without the portal it is plain chrome.
    let changed = Metrics::fraction_over(&plain, &portal, 8);
    assert!(
        changed > 0.02,
        "the portal changed only {:.3}% of the pixels",
        changed * 100.0
    );
}

#[test]
fn a_triangle_range_portal_must_be_planar_and_in_range() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cube.obj"), obj(&FACES)).unwrap();
    let whole = load(
        dir.path(),
        "whole.toml",
        format!("{COMMON}{}", block("cube.obj", false)),
    );
    let Some(ctx) = gpu() else {
        return;
    };
    let mut renderer = Renderer::with_context(ctx, &whole).unwrap();
    let bent = renderer.add_triangle_mirror(&whole, 2, 8..12, ReflectTechnique::Stencil);
    assert!(bent.unwrap_err().to_string().contains("one plane"));
    let outside = renderer.add_triangle_mirror(&whole, 2, 10..13, ReflectTechnique::Stencil);
    assert!(outside.unwrap_err().to_string().contains("10..13"));
    renderer
        .add_triangle_mirror(&whole, 2, 10..12, ReflectTechnique::Stencil)
        .unwrap();
    let twice = renderer.add_triangle_mirror(&whole, 2, 11..12, ReflectTechnique::Stencil);
    assert!(twice.unwrap_err().to_string().contains("another portal"));
}
