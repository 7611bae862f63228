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

/// Mixed convexity: a point seen twice (outside and inside the ring, the
/// saddle of the gourd's waist) is drawn at one of its images only, so the
/// smooth techniques lose there (docs/curved-reflectors.md). These bounds
/// are the measured errors (+5%) and guard against regressions; the gourd
/// and ring numbers are worse than envmap's, as the docs say.
#[test]
fn mixed_convexity_errors_stay_where_measured() {
    for (name, bounds) in [
        ("chrome_gourd", [0.044, 0.039, 0.070, 0.084]),
        ("chrome_ring", [0.071, 0.069, 0.257, 0.117]),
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
