//! Scene pipelines with the colour output set per draw
//! (`VK_EXT_extended_dynamic_state3`, `Context::dynamic_output`) draw the
//! same pixels as the three pipelines per pass that a context with
//! `static_output` makes, validation clean both ways.
//!
//! The showcase at 160×90 and bounces 2 draws through all three scene
//! pipeline sets (linear, exact refraction, curved) in every pass they
//! have: shaded, stencil marks and blended mirror surfaces; with
//! `stencil-erase` and `texture` on its mirrors, their own marks and
//! surfaces too.

mod common;

use mirage::gpu::ContextOptions;
use mirage::scene::ReflectTechnique;
use mirage::Renderer;

#[test]
fn per_draw_output_draws_what_three_pipelines_draw() {
    let Some(dynamic) = common::gpu() else {
        return;
    };
    let Some(fixed) = common::gpu_with(ContextOptions {
        static_output: true,
        ..Default::default()
    }) else {
        return;
    };
    assert!(fixed.dynamic_output().is_none());
    if dynamic.dynamic_output().is_none() {
        // Both contexts take the static path: nothing to compare.
        eprintln!("SKIPPED: this device cannot set the colour output per draw");
        assert!(
            std::env::var_os("CI").is_none(),
            "lavapipe offers VK_EXT_extended_dynamic_state3: CI must test both paths"
        );
        return;
    }
    let counts = [dynamic.validation(), fixed.validation()];
    for technique in [
        None,
        Some(ReflectTechnique::StencilErase),
        Some(ReflectTechnique::Texture),
    ] {
        let mut scene = common::small_showcase();
        if let Some(t) = technique {
            scene.set_reflect_technique(t);
        }
        let render = |ctx: &std::sync::Arc<mirage::gpu::Context>| {
            Renderer::with_context(ctx.clone(), &scene)
                .unwrap()
                .render()
                .unwrap()
        };
        let (a, b) = (render(&dynamic), render(&fixed));
        assert!(a == b, "{technique:?}: the two paths drew different pixels");
    }
    for c in counts {
        assert_eq!(c.total(), 0, "validation messages");
    }
}
