//! One file per reflection / refraction technique (DESIGN.md). None is
//! implemented yet: reflectors and refractors render with their local colour,
//! and the renderer says so once per scene.

use crate::scene::Scene;

/// Logs, once, which objects show only their local colour because their
/// technique does not exist yet.
pub fn announce_fallbacks(scene: &Scene) {
    let pending: Vec<String> = scene
        .optical_objects()
        .filter_map(|o| match (&o.reflect, &o.refract) {
            (Some(r), _) => Some(format!("reflector `{}` ({})", o.name, r.technique)),
            (_, Some(r)) => Some(format!("refractor `{}` ({})", o.name, r.technique)),
            _ => None,
        })
        .collect();
    if !pending.is_empty() {
        log::warn!(
            "{} render with local colour only: reflection and refraction techniques are not implemented yet",
            pending.join(", ")
        );
    }
}
