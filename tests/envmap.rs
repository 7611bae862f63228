//! Dynamic cube maps: `envmap-vertex` and `envmap-pixel` on closed
//! refractors, `envmap` on curved reflectors, measured against the reference
//! ray tracer; goldens; the error against cube resolution.

mod common;

use std::path::Path;

use common::{check_golden, gpu};
use image::RgbImage;
use mirage::compare::{compare, Metrics};
use mirage::scene::RefractTechnique;
use mirage::{Renderer, Scene};

fn scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.set_size(320, 180).unwrap();
    scene
}

/// Renders validated, with every closed refractor drawn by `technique` and
/// cube maps of `resolution` (None: the scene's).
fn render(
    scene: &Scene,
    technique: Option<RefractTechnique>,
    resolution: Option<u32>,
) -> Option<RgbImage> {
    let mut scene = scene.clone();
    for o in &mut scene.objects {
        if let Some(r) = o.refract.as_mut() {
            if let Some(t) = technique {
                r.technique = t;
            }
            r.resolution = resolution.or(r.resolution);
        }
        if let Some(r) = o.reflect.as_mut() {
            r.resolution = resolution.or(r.resolution);
        }
    }
    let ctx = gpu()?;
    let counts = ctx.validation();
    let image = Renderer::with_context(ctx, &scene)
        .unwrap()
        .render()
        .unwrap();
    assert_eq!(counts.total(), 0, "validation messages");
    Some(image)
}

/// (envmap-vertex, envmap-pixel) against the reference, with goldens.
fn refraction(name: &str) -> Option<(Metrics, Metrics)> {
    let scene = scene(name);
    let reference = mirage::reference::render(&scene, false);
    let vertex = render(&scene, Some(RefractTechnique::EnvmapVertex), None)?;
    let pixel = render(&scene, Some(RefractTechnique::EnvmapPixel), None)?;
    check_golden(&format!("{name}-envmap-vertex"), &vertex);
    check_golden(&format!("{name}-envmap-pixel"), &pixel);
    let (v, p) = (
        compare(&reference, &vertex).unwrap(),
        compare(&reference, &pixel).unwrap(),
    );
    eprintln!("{name}: envmap-vertex {v}\n{name}: envmap-pixel {p}");
    Some((v, p))
}

/// Through both interfaces and with parallax, `envmap-pixel` must be closer
/// to the reference than the single-interface `envmap-vertex`.
fn pixel_beats_vertex(name: &str, margin: f32) {
    let Some((v, p)) = refraction(name) else {
        return;
    };
    assert!(
        p.flip_mean * margin < v.flip_mean,
        "{name}: envmap-pixel {p} is not clearly closer than envmap-vertex {v}"
    );
}

#[test]
fn glass_ball_near_stripes() {
    pixel_beats_vertex("glass_ball_near", 1.2);
}

#[test]
fn glass_ball_1m_from_stripes() {
    pixel_beats_vertex("glass_ball_1m", 1.2);
}

#[test]
fn glass_ball_far_from_stripes() {
    pixel_beats_vertex("glass_ball_far", 1.5);
}

#[test]
fn glass_cube() {
    pixel_beats_vertex("glass_cube", 1.2);
}

#[test]
fn glass_torus() {
    pixel_beats_vertex("glass_torus", 1.5);
}

/// `envmap` on curved reflectors: a parallax-corrected reflection of what is
/// around. Its error is reported; the bound says it shows the surroundings
/// (a reflection drawn wrong way round or from the wrong face is far off).
fn reflection(name: &str, bound: f32) {
    let scene = scene(name);
    let reference = mirage::reference::render(&scene, false);
    let Some(image) = render(&scene, None, None) else {
        return;
    };
    check_golden(&format!("{name}-envmap"), &image);
    let m = compare(&reference, &image).unwrap();
    eprintln!("{name}: envmap {m}");
    assert!(m.flip_mean <= bound, "{name}: envmap {m}");
}

#[test]
fn chrome_ball() {
    reflection("chrome_ball", 0.025);
}

#[test]
fn chrome_torus() {
    reflection("chrome_torus", 0.045);
}

/// Error against cube resolution for one scene (the table in docs/cube-maps.md).
#[test]
fn error_against_cube_resolution() {
    let scene = scene("glass_ball_1m");
    let reference = mirage::reference::render(&scene, false);
    let mut rows = Vec::new();
    let mut rows_m = Vec::new();
    for resolution in [64, 128, 256, 512] {
        let Some(image) = render(&scene, None, Some(resolution)) else {
            return;
        };
        let m = compare(&reference, &image).unwrap();
        rows.push(format!(
            "| {resolution} | {:.4} | {:.2}% |",
            m.flip_mean,
            m.over[2] * 100.0
        ));
        rows_m.push(m.flip_mean);
    }
    eprintln!(
        "| cube face | FLIP | over 32/255 |\n|---|---|---|\n{}",
        rows.join("\n")
    );
    // At 320×180 the ball covers about 60 pixels: even 64² faces resolve what
    // it shows, and the two-interface approximation dominates the error. The
    // claim measured: no larger face is closer to the reference than 64² by
    // more than 0.002 (larger faces buy nothing for an object this small).
    let smallest = rows_m[0];
    assert!(
        rows_m.iter().all(|&m| m > smallest - 0.002),
        "a larger cube face is clearly closer than 64²: {rows_m:?}"
    );
}

/// What the viewer's panel does: change a cube-map object's technique, face
/// size and ior between frames; changing back restores the frame.
#[test]
fn probe_settings_change_between_frames() {
    let scene = scene("glass_ball_1m");
    let Some(ctx) = gpu() else {
        return;
    };
    let counts = ctx.validation();
    {
        let mut renderer = Renderer::with_context(ctx, &scene).unwrap();
        let [(ball, technique, resolution, ior)] = renderer.probes()[..] else {
            panic!("one cube-map object: {:?}", renderer.probes());
        };
        let first = renderer.render().unwrap();
        let vertex = mirage::render::portal::Kind::Refract(RefractTechnique::EnvmapVertex);
        let mut changed = Vec::new();
        for (t, r, i) in [
            (vertex, resolution, ior),
            (technique, 32, ior),
            (technique, resolution, 1.9),
        ] {
            renderer.set_probe(ball, t, r, i);
            changed.push(Metrics::fraction_over(
                &first,
                &renderer.render().unwrap(),
                8,
            ));
        }
        renderer.set_probe(ball, technique, resolution, ior);
        assert_eq!(
            first,
            renderer.render().unwrap(),
            "changing back restores the frame"
        );
        assert!(
            changed.iter().all(|&c| c > 0.001),
            "each change shows: {changed:?}"
        );
    }
    assert_eq!(counts.total(), 0, "validation messages");
}

/// A chrome ball at the centre of a room whose six walls have six colours:
/// its reflection shows each wall in the direction the cube map holds it
/// (a face rendered in the wrong orientation or order shows the wrong
/// colour there). Sampled along the ball's rim and centre, against the
/// reference.
#[test]
fn cube_faces_hold_the_walls_they_face() {
    let mut text = String::from(
        "[render]\nwidth = 161\nheight = 161\nambient = [1.0, 1.0, 1.0]\nbounces = 1\n\
         [camera]\neye = [0.0, 0.0, 1.6]\ntarget = [0.0, 0.0, 0.0]\nfov_y = 40.0\n\
         [materials.chrome]\ndiffuse = [0.0, 0.0, 0.0]\nreflectance = [1.0, 1.0, 1.0]\n",
    );
    // (colour, translate, rotate): planes facing into the room.
    let walls = [
        ("1.0, 0.0, 0.0", "2.0, 0.0, 0.0", "0.0, 0.0, 90.0"),
        ("0.0, 1.0, 1.0", "-2.0, 0.0, 0.0", "0.0, 0.0, -90.0"),
        ("0.0, 1.0, 0.0", "0.0, 2.0, 0.0", "180.0, 0.0, 0.0"),
        ("1.0, 0.0, 1.0", "0.0, -2.0, 0.0", "0.0, 0.0, 0.0"),
        ("0.0, 0.0, 1.0", "0.0, 0.0, 2.0", "-90.0, 0.0, 0.0"),
        ("1.0, 1.0, 0.0", "0.0, 0.0, -2.0", "90.0, 0.0, 0.0"),
    ];
    for (i, (colour, at, rotate)) in walls.iter().enumerate() {
        text += &format!(
            "[materials.wall{i}]\ndiffuse = [{colour}]\n[[object]]\nprimitive = \"plane\"\nmaterial = \"wall{i}\"\ntranslate = [{at}]\nrotate = [{rotate}]\nscale = 4.0\n"
        );
    }
    text += "[[object]]\nname = \"ball\"\nprimitive = \"sphere\"\nmaterial = \"chrome\"\nsegments = 96\nscale = 1.0\n[object.reflect]\ntechnique = \"envmap\"\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("room.toml");
    std::fs::write(&path, text).unwrap();
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let reference = mirage::reference::render(&scene, false);
    let Some(image) = render(&scene, None, None) else {
        return;
    };
    // Centre (the wall behind the camera), and towards each side of the rim
    // (the walls to the sides, above and below; near the edge, the far wall).
    let c = 80u32;
    for (x, y) in [
        (c, c),
        (c + 30, c),
        (c - 30, c),
        (c, c - 30),
        (c, c + 30),
        (c, 4),
    ] {
        let (a, b) = (image.get_pixel(x, y), reference.get_pixel(x, y));
        let delta = (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap();
        assert!(delta <= 48, "pixel ({x}, {y}): {a:?}, reference {b:?}");
    }
    let m = compare(&reference, &image).unwrap();
    eprintln!("six walls: {m}");
    assert!(m.flip_mean < 0.01, "{m}");
}

/// With virtual scenes off (`mirage bench`'s baseline) a cube-map object is
/// ordinary geometry: the frame equals the scene without its `[refract]`.
#[test]
fn virtual_scenes_off_draw_probes_as_ordinary_objects() {
    let scene = scene("glass_ball_1m");
    let mut plain = scene.clone();
    for o in &mut plain.objects {
        o.refract = None;
    }
    let Some(ctx) = gpu() else {
        return;
    };
    let counts = ctx.validation();
    let off = {
        let mut renderer = Renderer::with_context(ctx, &scene).unwrap();
        // A frame with its cube map first, so that a surface drawn from a
        // map this frame did not render would show the old one.
        renderer.render().unwrap();
        renderer.set_virtual_scenes(false);
        renderer.render().unwrap()
    };
    assert_eq!(counts.total(), 0, "validation messages");
    assert_eq!(off, render(&plain, None, None).unwrap());
}

/// An eye inside a closed refractor sees out through its back faces (each an
/// interface from `ior` into air, docs/scene-format.md), with either technique:
/// they were culled, and the ball vanished (FLIP 0.550 against the
/// reference: the stripes untinted and unrefracted). What is left is the
/// cube map's parallax: the map is taken from the ball's centre and the eye
/// is 0.26 from it, so rays that pass a stripe's edge, or meet the floor
/// where the map saw a stripe, find the wrong surface (0.185 measured with
/// both techniques).
#[test]
fn an_eye_inside_a_closed_refractor_sees_out_through_it() {
    let mut scene = scene("glass_ball_1m");
    scene.camera.eye = glam::Vec3::new(0.0, 0.8, 0.25);
    scene.camera.target = glam::Vec3::new(0.0, 0.9, -1.0);
    scene.camera.fov_y = 70.0;
    let reference = mirage::reference::render(&scene, false);
    for technique in [
        RefractTechnique::EnvmapVertex,
        RefractTechnique::EnvmapPixel,
    ] {
        let Some(image) = render(&scene, Some(technique), None) else {
            return;
        };
        let m = compare(&reference, &image).unwrap();
        eprintln!("inside glass_ball_1m, {technique:?}: {m}");
        assert!(m.flip_mean < 0.2, "{technique:?}: {m}");
    }
}
