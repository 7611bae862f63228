//! How finely the scene is split for the passes that bend edges (exact
//! refraction, `interpolated` and `explosion`): `render.max_edge`, or its
//! default, and the bound that keeps a small one from taking the process
//! down.

use crate::error::{Error, Result};
use crate::scene::Scene;

/// The longest edge the scene is split to: `render.max_edge`, else 1/64 of
/// the scene's bounding-box diagonal; refused where it would make too many
/// vertices ([`MAX_SUBDIVIDED`]).
pub fn max_edge(scene: &Scene) -> Result<f32> {
    let max_edge = scene
        .render
        .max_edge
        .unwrap_or_else(|| default_max_edge(scene));
    check(scene, max_edge)?;
    Ok(max_edge)
}

/// The most vertices the subdivided scene may have before welding (512 MiB
/// of them): one curved view of more could not be placed
/// ([`crate::render::MAX_PLACED`], two vec4 a vertex), and exact refraction
/// would draw that many per view on one thread.
pub const MAX_SUBDIVIDED: u64 = crate::render::MAX_PLACED / 2;

/// Refuses a `max_edge` that would split the scene into more than
/// [`MAX_SUBDIVIDED`] vertices, or into more than the machine's memory can
/// hold, before any is made (a small `render.max_edge` would otherwise take
/// the process down allocating them).
fn check(scene: &Scene, max_edge: f32) -> Result<()> {
    let bound: u64 = scene
        .objects
        .iter()
        .map(|o| o.mesh.subdivided_vertex_bound(max_edge))
        .sum();
    let refuse = |message: String| Error::input(&scene.source, "render.max_edge", message);
    if bound > MAX_SUBDIVIDED {
        return Err(refuse(format!(
            "{max_edge} splits the scene into up to {bound} vertices (at most {MAX_SUBDIVIDED}); \
             raise it"
        )));
    }
    // 32 bytes a vertex, and about as many again of indices, while made and uploaded.
    crate::host::check_memory(bound * 128, || {
        format!("splitting the scene to edges of {max_edge}")
    })
    .map_err(refuse)
}

/// 1/64 of the scene's bounding-box diagonal: at the showcase's size about
/// 15 cm, and the pool's floor of 4 m becomes a 27 × 27 grid per triangle.
fn default_max_edge(scene: &Scene) -> f32 {
    let (lo, hi) = scene.bounds();
    ((hi - lo).length() / 64.0).max(1e-3)
}
