//! Curved reflectors by virtual objects (`facets`, `interpolated`,
//! `explosion`) against the reference ray tracer, with `envmap` as the
//! baseline; goldens for every scene × technique.

mod common;

use std::path::Path;

use common::{check_golden, gpu};
use mirage::compare::{compare, Metrics};
use mirage::scene::ReflectTechnique;
use mirage::{Renderer, Scene};

const TECHNIQUES: [ReflectTechnique; 4] = [
    ReflectTechnique::Envmap,
    ReflectTechnique::Facets,
    ReflectTechnique::Interpolated,
    ReflectTechnique::Explosion,
];

/// FLIP of each technique (in `TECHNIQUES` order) on scene `name` at 320×180,
/// validated, each image checked against its golden.
fn measure(name: &str) -> Option<Vec<Metrics>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.set_size(320, 180).unwrap();
    let reference = mirage::reference::render(&scene, false);
    let ctx = gpu()?;
    let mut out = Vec::new();
    for t in TECHNIQUES {
        let mut s = scene.clone();
        s.set_reflect_technique(t);
        let counts = ctx.validation();
        let image = Renderer::with_context(ctx.clone(), &s)
            .unwrap()
            .render()
            .unwrap();
        assert_eq!(counts.total(), 0, "{name} {t}: validation messages");
        check_golden(&format!("{name}-{t}"), &image);
        let m = compare(&reference, &image).unwrap();
        eprintln!("{name}: {t} {m}");
        out.push(m);
    }
    Some(out)
}

/// Nearby objects are where a cube map's parallax fails: on a sphere the
/// smooth virtual-object techniques are clearly closer than `envmap`
/// (measured FLIP: envmap 0.039, interpolated 0.026, explosion 0.024).
#[test]
fn sphere_virtual_objects_beat_the_cube_map() {
    let Some(m) = measure("chrome_sphere") else {
        return;
    };
    let envmap = m[0].flip_mean;
    for (i, name) in [(2, "interpolated"), (3, "explosion")] {
        assert!(
            m[i].flip_mean < 0.8 * envmap,
            "{name} {} is not clearly closer than envmap {}",
            m[i],
            m[0]
        );
    }
    assert!(m[1].flip_mean < 0.03, "facets {}", m[1]);
}

/// On a faceted gem `facets` is exact: what is left is rasterisation
/// (measured FLIP 0.0026, no pixel over 32/255).
#[test]
fn facets_match_the_reference_on_the_gem() {
    let Some(m) = measure("gem_mirror") else {
        return;
    };
    assert!(m[1].flip_mean < 0.005, "facets {}", m[1]);
    assert!(m[1].over[2] < 0.0005, "facets {}", m[1]);
    // The smooth techniques blend across facet edges and are far off.
    assert!(m[3].flip_mean > 5.0 * m[1].flip_mean, "explosion {}", m[3]);
}

/// Mixed convexity: each sheet (a part of one curvature sign) is a portal
/// of its own, so a point seen in both bulbs of the gourd shows in both;
/// what is left is at the rims and where a sheet would see itself (the
/// torus's inner half across the hole; docs/curved-reflectors.md). These
/// whole-image bounds are the measured errors (+5%) and guard against
/// regressions: on the gourd `explosion` is now under `envmap` (0.038
/// against 0.041, from 0.080 as one sheet), on the ring still far over.
#[test]
fn mixed_convexity_errors_stay_where_measured() {
    for (name, bounds) in [
        ("chrome_gourd", [0.044, 0.036, 0.045, 0.041]),
        ("chrome_ring", [0.071, 0.069, 0.121, 0.112]),
    ] {
        let Some(m) = measure(name) else {
            return;
        };
        for (i, t) in TECHNIQUES.iter().enumerate() {
            assert!(
                m[i].flip_mean < bounds[i],
                "{name} {t}: {} over {}",
                m[i],
                bounds[i]
            );
        }
    }
}

/// Which pixels of the reflector show the nearby objects, in the reference
/// or in `image`: where removing them changes the reflector's pixels.
fn nearby_mask(
    on_reflector: &[bool],
    with: (&image::RgbImage, &image::RgbImage),
    without: (&image::RgbImage, &image::RgbImage),
) -> Vec<bool> {
    let changed = |a: &image::RgbImage, b: &image::RgbImage| -> Vec<bool> {
        a.pixels()
            .zip(b.pixels())
            .map(|(p, q)| (0..3).any(|c| p.0[c].abs_diff(q.0[c]) > 8))
            .collect()
    };
    let (r, t) = (changed(with.0, without.0), changed(with.1, without.1));
    (0..on_reflector.len())
        .map(|i| on_reflector[i] && (r[i] || t[i]))
        .collect()
}

/// FLIP over the reflector's pixels that show nearby objects, per technique.
fn nearby_errors(name: &str) -> Option<Vec<f32>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.set_size(320, 180).unwrap();
    let mut without = scene.clone();
    without
        .objects
        .retain(|o| o.reflect.is_some() || o.name == "floor" || o.name == "yellow wall");
    assert!(without.objects.len() < scene.objects.len());
    let tracer = mirage::reference::Reference::new(&scene);
    let on_reflector: Vec<bool> = (0..180)
        .flat_map(|y| (0..320).map(move |x| (x, y)))
        .map(|(x, y)| tracer.mirror_depth(x, y, 1) == 1)
        .collect();
    let reference = mirage::reference::render(&scene, false);
    let reference_without = mirage::reference::render(&without, false);
    let ctx = gpu()?;
    let mut out = Vec::new();
    for t in TECHNIQUES {
        let render = |s: &Scene| {
            let mut s = s.clone();
            s.set_reflect_technique(t);
            Renderer::with_context(ctx.clone(), &s)
                .unwrap()
                .render()
                .unwrap()
        };
        let (image, image_without) = (render(&scene), render(&without));
        let mask = nearby_mask(
            &on_reflector,
            (&reference, &image),
            (&reference_without, &image_without),
        );
        let share = mask.iter().filter(|&&m| m).count();
        let e = mirage::compare::masked_flip(&reference, &image, &mask).unwrap();
        eprintln!("{name}: {t} nearby FLIP {e:.4} over {share} px");
        out.push(e);
    }
    Some(out)
}

/// What the issue asks of the smooth techniques: nearby objects seen where
/// the reference sees them. Measured over the reflector's pixels that show
/// a nearby object in either image (FLIP, 320×180): sphere envmap 0.479,
/// interpolated 0.108, explosion 0.104; gourd 0.429, 0.176, 0.173 (one
/// portal per sheet; with the gourd as one sheet they were 0.373 and
/// 0.643). The torus is a regression bound (measured +5%): its inner half
/// sees itself across the hole, which a sheet never shows, so nearby
/// objects show there that the reference sees hidden (envmap 0.455,
/// facets 0.321, interpolated 0.647, explosion 0.588).
#[test]
fn nearby_objects_show_where_the_reference_shows_them() {
    for name in ["chrome_sphere", "chrome_gourd"] {
        let Some(e) = nearby_errors(name) else {
            return;
        };
        for (i, t) in [(2, "interpolated"), (3, "explosion")] {
            assert!(
                e[i] < 0.6 * e[0],
                "{name} {t}: nearby-object FLIP {} is not clearly under envmap's {}",
                e[i],
                e[0]
            );
        }
    }
    let Some(e) = nearby_errors("chrome_ring") else {
        return;
    };
    for (i, bound) in [0.478, 0.337, 0.679, 0.617].iter().enumerate() {
        assert!(
            e[i] < *bound,
            "chrome_ring {}: {} over {bound}",
            TECHNIQUES[i],
            e[i]
        );
    }
}
