//! The reference ray tracer against answers computed by hand.

use std::path::Path;

use glam::Vec3;
use mirage::reference::Reference;
use mirage::scene::Files;
use mirage::Scene;

/// A mirror in the plane z = 0 facing +Z, a small green emissive ball in front
/// of it at P, the eye on the +Z axis. Nothing is lit: only emission and the
/// blue background show, so each pixel's colour says what its ray hit.
fn mirror_scene(bounces: u32) -> Scene {
    mirror_scene_with(bounces, "")
}

/// [`mirror_scene`] with `extra` TOML after it (more objects).
fn mirror_scene_with(bounces: u32, extra: &str) -> Scene {
    let text = format!(
        r#"
[render]
width = 160
height = 90
background = [0.0, 0.0, 0.5]
ambient = [0.0, 0.0, 0.0]
bounces = {bounces}

[camera]
eye = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
fov_y = 40.0

[materials.mirror]
diffuse = [0.0, 0.0, 0.0]
reflectance = [1.0, 1.0, 1.0]

[materials.green]
diffuse = [0.0, 0.0, 0.0]
emissive = [0.0, 1.0, 0.0]

[[object]]
name = "mirror"
primitive = "plane"
material = "mirror"
rotate = [90.0, 0.0, 0.0]
scale = 4.0
[object.reflect]

[[object]]
name = "ball"
primitive = "sphere"
material = "green"
translate = [0.6, 0.3, 1.0]
scale = 0.2
{extra}"#
    );
    Scene::from_toml(&text, Path::new("mirror.toml"), Files::disk(".")).unwrap()
}

/// The pixel whose centre ray is closest to the ray from the eye towards `p`.
fn pixel_towards(scene: &Scene, p: Vec3) -> (u32, u32) {
    let cam = &scene.camera;
    let want = (p - cam.eye).normalize();
    let (w, h) = (scene.render.width, scene.render.height);
    let mut best = (0, 0, f32::MAX);
    for y in 0..h {
        for x in 0..w {
            let d = cam.ray_direction(x as f32 + 0.5, y as f32 + 0.5, w, h);
            let err = (d - want).length();
            if err < best.2 {
                best = (x, y, err);
            }
        }
    }
    (best.0, best.1)
}

#[test]
fn a_flat_mirror_shows_the_object_where_geometry_says() {
    let scene = mirror_scene(1);
    let reference = Reference::new(&scene);
    let ball = Vec3::new(0.6, 0.3, 1.0);
    // Reflecting P in z = 0 gives its virtual image P' = (0.6, 0.3, -1). The eye
    // ray towards P' crosses the mirror at 4/5 of the way: (0.48, 0.24, 0), well
    // inside the 4×4 mirror, so that pixel must see the ball's emission.
    let image = Vec3::new(0.6, 0.3, -1.0);
    let crossing = scene.camera.eye + (image - scene.camera.eye) * 0.8;
    assert!((crossing - Vec3::new(0.48, 0.24, 0.0)).length() < 1e-6);
    let (x, y) = pixel_towards(&scene, image);
    assert_eq!(
        reference.pixel(x, y),
        Vec3::new(0.0, 1.0, 0.0),
        "reflection of the ball at pixel ({x}, {y})"
    );
    // The ball itself, seen directly.
    let (dx, dy) = pixel_towards(&scene, ball);
    assert_eq!(
        reference.pixel(dx, dy),
        Vec3::new(0.0, 1.0, 0.0),
        "the ball at ({dx}, {dy})"
    );
    assert!(
        dx > x && dy < y,
        "the image lies nearer the centre than the ball (it is farther away)"
    );
    // Mirrored at the centre of the image: the ray goes straight back past the
    // ball and sees the background.
    assert_eq!(reference.pixel(80, 45), Vec3::new(0.0, 0.0, 0.5));
    // Pixels on the far side of the axis see neither the ball nor its image.
    let (ox, oy) = pixel_towards(&scene, Vec3::new(-0.6, -0.3, -1.0));
    assert_eq!(reference.pixel(ox, oy), Vec3::new(0.0, 0.0, 0.5));
}

/// A huge object far from everything else does not move where the mirror's
/// rays start: the start offset was relative to the whole scene's size, so a
/// plane of 2e5 across, 1e4 below, made every reflected ray start over a
/// unit off the mirror, past the ball 1 unit in front of it.
#[test]
fn a_huge_far_object_does_not_hide_what_a_mirror_shows() {
    let floor = "[[object]]\nname = \"far floor\"\nprimitive = \"plane\"\n\
                 material = \"mirror\"\ntranslate = [0.0, -1.0e4, 0.0]\nscale = 1.0e5\n";
    let scene = mirror_scene_with(1, floor);
    let reference = Reference::new(&scene);
    let (x, y) = pixel_towards(&scene, Vec3::new(0.6, 0.3, -1.0));
    assert_eq!(
        reference.pixel(x, y),
        Vec3::new(0.0, 1.0, 0.0),
        "reflection of the ball at pixel ({x}, {y})"
    );
}

#[test]
fn with_no_bounces_a_mirror_shows_its_local_colour_only() {
    let scene = mirror_scene(0);
    let reference = Reference::new(&scene);
    let (x, y) = pixel_towards(&scene, Vec3::new(0.6, 0.3, -1.0));
    assert_eq!(
        reference.pixel(x, y),
        Vec3::ZERO,
        "the mirror's own colour is black"
    );
}

#[test]
fn rendering_is_deterministic_and_sized() {
    let scene = mirror_scene(1);
    let a = mirage::reference::render(&scene, false);
    let b = mirage::reference::render(&scene, false);
    assert_eq!(a.dimensions(), (160, 90));
    assert!(a.as_raw() == b.as_raw());
}

/// The viewer's picking: the object the eye ray of a pixel meets first.
#[test]
fn object_at_names_the_first_object_a_pixel_sees() {
    let scene = mirror_scene(1);
    let reference = Reference::new(&scene);
    let index = |name: &str| scene.objects.iter().position(|o| o.name == name);
    let ball = pixel_towards(&scene, Vec3::new(0.6, 0.3, 1.0));
    assert_eq!(reference.object_at(ball.0, ball.1), index("ball"));
    // Beside the ball, the mirror behind it; at the image's corner, beyond
    // the 4-unit mirror, nothing.
    let beside = pixel_towards(&scene, Vec3::new(-0.6, -0.3, 0.0));
    assert_eq!(reference.object_at(beside.0, beside.1), index("mirror"));
    assert_eq!(reference.object_at(0, 0), None);
}

/// A point light in a plane's own plane lights it with N·L = 0 exactly: no
/// diffuse and, by "only where N·L > 0", no highlight either (with
/// shininess 0 the highlight is the full `specular`). The hit point was
/// taken along the ray, a rounding off the plane, and 164 of the plane's
/// 1156 pixels flickered to the full highlight.
#[test]
fn a_light_in_the_surfaces_plane_adds_nothing() {
    let text = r#"
        [render]
        width = 64
        height = 36
        ambient = [0.1, 0.1, 0.1]
        [camera]
        eye = [0.0, 5.0, 0.01]
        target = [0.0, 0.0, 0.0]
        [[light]]
        type = "point"
        position = [0.3, 0.0, 0.2]
        [materials.m]
        diffuse = [0.5, 0.5, 0.5]
        specular = [0.5, 0.5, 0.5]
        shininess = 0.0
        [[object]]
        primitive = "plane"
        material = "m"
        scale = 4.0
    "#;
    let scene = Scene::from_toml(text, Path::new("inplane.toml"), Files::disk(".")).unwrap();
    let image = mirage::reference::render(&scene, false);
    // Ambient only: 0.1 × 0.5 = 0.05 linear, 63 in sRGB; the background elsewhere.
    let background = image::Rgb([39, 39, 48]);
    let lit: Vec<_> = image.pixels().filter(|&&p| p != background).collect();
    assert_eq!(lit.len(), 1156, "the plane's pixels");
    assert!(
        lit.iter().all(|p| p.0 == [63, 63, 63]),
        "{:?}",
        lit.iter().find(|p| p.0 != [63, 63, 63])
    );
}
