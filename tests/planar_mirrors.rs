//! Planar mirrors: each of the three techniques on each mirror scene, measured
//! against the reference ray tracer, against each other, and against goldens.

mod common;

use std::path::Path;

use common::{check_golden, gpu, render_validated};
use image::RgbImage;
use mirage::compare::{compare, Metrics};
use mirage::render::MirrorCorrections;
use mirage::scene::ReflectTechnique;
use mirage::{Renderer, Scene};

const TECHNIQUES: [ReflectTechnique; 3] = [
    ReflectTechnique::Stencil,
    ReflectTechnique::StencilErase,
    ReflectTechnique::Texture,
];

/// Bounds from the issue: FLIP mean at most 0.02, under 1% of pixels over 32/255.
fn within_bounds(m: &Metrics) -> bool {
    m.flip_mean <= 0.02 && m.over[2] < 0.01
}

fn scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.set_size(320, 180).unwrap();
    scene
}

/// Renders `scene` with every planar mirror drawn by `technique`, validated.
fn render(
    scene: &Scene,
    technique: ReflectTechnique,
    corrections: MirrorCorrections,
) -> Option<RgbImage> {
    let ctx = gpu()?;
    let counts = ctx.validation();
    let image = {
        let mut renderer = Renderer::with_context(ctx, scene).unwrap();
        renderer.set_planar_technique(technique);
        renderer.set_mirror_corrections(corrections);
        renderer.render().unwrap()
    };
    assert_eq!(counts.total(), 0, "validation messages with {technique}");
    Some(image)
}

/// Every technique against the reference and against each other; goldens for each.
fn check_scene(name: &str) {
    let scene = scene(name);
    let reference = mirage::reference::render(&scene, false);
    let mut images = Vec::new();
    let mut failures = Vec::new();
    for technique in TECHNIQUES {
        let Some(image) = render(&scene, technique, MirrorCorrections::default()) else {
            return;
        };
        let m = compare(&reference, &image).unwrap();
        eprintln!("{name} {technique}: {m}");
        if !within_bounds(&m) {
            failures.push(format!("{technique} vs reference: {m}"));
        }
        check_golden(&format!("{name}-{technique}"), &image);
        images.push((technique, image));
    }
    for (i, (a, ia)) in images.iter().enumerate() {
        for (b, ib) in &images[i + 1..] {
            let m = compare(ia, ib).unwrap();
            eprintln!("{name} {a} vs {b}: {m}");
            if !within_bounds(&m) {
                failures.push(format!("{a} vs {b}: {m}"));
            }
        }
    }
    assert!(failures.is_empty(), "{name}: {}", failures.join("; "));
}

#[test]
fn floor_mirror() {
    check_scene("floor_mirror");
}

#[test]
fn wall_mirror_with_an_object_through_it() {
    check_scene("wall_mirror");
}

#[test]
fn small_mirror_at_a_grazing_angle() {
    check_scene("grazing_mirror");
}

#[test]
fn two_mirrors_in_one_view() {
    check_scene("two_mirrors");
}

/// Without the clip plane, the tilted box's far half and the column behind
/// the mirror show up in the reflection.
#[test]
fn the_clip_plane_is_needed() {
    let scene = scene("wall_mirror");
    let reference = mirage::reference::render(&scene, false);
    let off = MirrorCorrections {
        clip_plane: false,
        ..Default::default()
    };
    for technique in TECHNIQUES {
        let Some(with) = render(&scene, technique, MirrorCorrections::default()) else {
            return;
        };
        let without = render(&scene, technique, off).unwrap();
        let (good, bad) = (
            compare(&reference, &with).unwrap(),
            compare(&reference, &without).unwrap(),
        );
        eprintln!("{technique}: with clip plane {good}; without {bad}");
        assert!(
            within_bounds(&good) && good.over[1] < 0.001,
            "{technique}: {good}"
        );
        // The column's reflection alone covers well over 1% of the image.
        assert!(
            bad.over[1] >= 0.01,
            "{technique}: the clip plane made no measurable difference: {bad}"
        );
    }
}

/// Without flipping the front face, culling keeps the back faces of the
/// virtual scene: reflections are drawn inside out.
#[test]
fn the_winding_flip_is_needed() {
    let scene = scene("floor_mirror");
    let reference = mirage::reference::render(&scene, false);
    let off = MirrorCorrections {
        flip_winding: false,
        ..Default::default()
    };
    for technique in TECHNIQUES {
        let Some(without) = render(&scene, technique, off) else {
            return;
        };
        let bad = compare(&reference, &without).unwrap();
        eprintln!("{technique}: without the winding flip {bad}");
        assert!(
            !within_bounds(&bad),
            "{technique}: the winding flip made no measurable difference: {bad}"
        );
    }
}

/// A mirror seen from behind is invisible and reflects nothing: the image
/// equals the same scene without the mirror's reflection (bounces = 0), and a
/// mirror outside the view changes nothing either.
#[test]
fn mirrors_behind_or_outside_the_view_show_nothing() {
    let mut behind = scene("wall_mirror");
    behind.camera.eye = glam::Vec3::new(0.5, 1.4, -4.5);
    behind.camera.target = glam::Vec3::new(0.0, 0.8, 0.0);
    let mut away = scene("floor_mirror");
    away.camera.target = glam::Vec3::new(0.0, 6.0, 3.0); // looking 68° up, away from the floor
    for (name, seen) in [("seen from behind", &behind), ("outside the view", &away)] {
        let Some(ctx) = gpu() else { return };
        let counts = ctx.validation();
        let mut renderer = Renderer::with_context(ctx, seen).unwrap();
        let with = renderer.render().unwrap();
        // Costs nothing: no mirror path is drawn at all...
        assert!(
            renderer.last_frame_stats().paths.is_empty(),
            "{name}: {:?}",
            renderer.last_frame_stats()
        );
        // ...and shows nothing: the same image as with reflections off.
        renderer.set_bounces(0).unwrap();
        let without = renderer.render().unwrap();
        drop(renderer);
        assert_eq!(counts.total(), 0);
        assert!(
            with.as_raw() == without.as_raw(),
            "{name}: the mirror changed the image"
        );
    }
    let reference = mirage::reference::render(&behind, false);
    let image = render_validated(&behind).unwrap();
    assert!(within_bounds(&compare(&reference, &image).unwrap()));
}

#[test]
fn the_showcase_mirror_matches_the_reference_where_refraction_is_not_involved() {
    let mut scene = Scene::showcase().unwrap();
    scene.set_size(480, 270).unwrap();
    // The glass ball's technique does not exist yet; make it an ordinary
    // object in both renderers so that the comparison measures the mirror
    // (and the water, whose planar refraction exists).
    for o in &mut scene.objects {
        o.refract = o.refract.filter(|r| r.technique.is_planar());
    }
    let reference = mirage::reference::render(&scene, false);
    for technique in TECHNIQUES {
        let Some(image) = render(&scene, technique, MirrorCorrections::default()) else {
            return;
        };
        let m = compare(&reference, &image).unwrap();
        eprintln!("showcase {technique}: {m}");
        assert!(within_bounds(&m), "showcase {technique}: {m}");
    }
}

/// What the viewer's panel does: change a mirror's technique and texture
/// resolution between frames. The next frame shows it; changing back restores
/// the same bytes. A 64² reflection image is visibly blurrier than the frame-
/// sized one (the figures are printed).
#[test]
fn mirror_changes_take_effect_in_the_next_frame() {
    let scene = scene("floor_mirror");
    let reference = mirage::reference::render(&scene, false);
    let Some(ctx) = gpu() else { return };
    let counts = ctx.validation();
    let mut renderer = Renderer::with_context(ctx, &scene).unwrap();
    renderer.set_frames_in_flight(2);
    let (mirror, ..) = renderer.mirrors()[0];
    let stencil = renderer.render().unwrap();
    renderer.set_mirror(mirror, ReflectTechnique::Texture, Some(64));
    let low = renderer.render().unwrap();
    renderer.set_mirror(mirror, ReflectTechnique::Texture, None);
    let full = renderer.render().unwrap();
    renderer.set_mirror(mirror, ReflectTechnique::Stencil, None);
    let back = renderer.render().unwrap();
    drop(renderer);
    assert_eq!(counts.total(), 0);
    let (m_low, m_full) = (
        compare(&reference, &low).unwrap(),
        compare(&reference, &full).unwrap(),
    );
    eprintln!("texture 64x64: {m_low}\ntexture frame-sized: {m_full}");
    assert!(
        m_low.flip_mean > 2.0 * m_full.flip_mean,
        "a 64² image should resample visibly"
    );
    assert!(
        stencil.as_raw() == back.as_raw(),
        "switching back did not restore the image"
    );
}

/// A double-sided mirror — two mirrors in one plane, back to back — reflects
/// on both sides with every technique. The face turned away lies in the
/// other's plane; drawn in its reflection it covered the whole mirror (FLIP
/// 0.020, 7.6 % of pixels over 8/255 before; with a 1 cm gap it was right).
#[test]
fn a_double_sided_mirror_reflects_on_both_sides() {
    let body = |eye_z: f32| {
        format!(
            "[render]\nwidth = 320\nheight = 180\nbounces = 2\n\
             [camera]\neye = [0.0, 1.2, {eye_z}]\ntarget = [0.0, 1.0, -1.0]\n\
             [materials.mirror]\ndiffuse = [0.03, 0.03, 0.04]\nreflectance = [0.85, 0.85, 0.88]\n\
             [materials.red]\ndiffuse = [0.8, 0.15, 0.1]\n\
             [materials.floor]\ndiffuse = [0.5, 0.6, 0.5]\n\
             [[light]]\ntype = \"point\"\nposition = [1.0, 3.0, 2.0]\nintensity = 0.9\n\
             [[object]]\nprimitive = \"plane\"\nmaterial = \"floor\"\nscale = [4.0, 1.0, 4.0]\n\
             [[object]]\nprimitive = \"plane\"\nmaterial = \"mirror\"\ntranslate = [0.0, 1.0, -1.0]\nrotate = [90.0, 0.0, 0.0]\nscale = [1.5, 1.0, 1.0]\n[object.reflect]\n\
             [[object]]\nprimitive = \"plane\"\nmaterial = \"mirror\"\ntranslate = [0.0, 1.0, -1.0]\nrotate = [-90.0, 0.0, 0.0]\nscale = [1.5, 1.0, 1.0]\n[object.reflect]\n\
             [[object]]\nprimitive = \"sphere\"\nmaterial = \"red\"\ntranslate = [0.5, 0.5, 0.5]\nscale = 0.5\n\
             [[object]]\nprimitive = \"cube\"\nmaterial = \"red\"\ntranslate = [-0.5, 0.3, -2.5]\nscale = 0.3\n"
        )
    };
    for eye_z in [3.0f32, -5.0] {
        let scene = Scene::from_toml(
            &body(eye_z),
            Path::new("double.toml"),
            mirage::scene::Files::disk("."),
        )
        .unwrap();
        let reference = mirage::reference::render(&scene, false);
        for technique in TECHNIQUES {
            let Some(image) = render(&scene, technique, MirrorCorrections::default()) else {
                return;
            };
            let m = compare(&reference, &image).unwrap();
            eprintln!("double-sided, eye z {eye_z}, {technique}: {m}");
            assert!(
                within_bounds(&m) && m.over[1] < 0.001,
                "double-sided mirror seen from z = {eye_z} with {technique}: {m}"
            );
        }
    }
}
