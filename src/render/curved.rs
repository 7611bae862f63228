//! Curved reflectors drawn by virtual objects (`facets`, `interpolated`,
//! `explosion`): their triangles, uploaded once for the vertex programs
//! that reflect the scene in them, and their portals.

use super::portal::{corners, split_piece, Kind, Portal, PortalTransform};
use super::probe::DEFAULT_CUBE_SIZE;
use super::resources::Piece;
use super::view::CurvedReflector;
use crate::optics::curved::Triangle;
use crate::scene::{Object, Scene};

/// Explosion map side when `reflect.resolution` is not given. The repeated
/// lookup makes the size matter little: from 64² to 1024² the virtual
/// vertices of a sphere move by under 1 mm (`docs/curved-reflectors.md`).
pub const DEFAULT_MAP_SIZE: u32 = DEFAULT_CUBE_SIZE;

/// Every non-planar reflector of `scene` (whatever its technique, so that
/// the viewer can switch to any of them), as (object index, object), in
/// object order: the order of the curved-triangle buffer.
fn curved_objects(scene: &Scene) -> impl Iterator<Item = (usize, &Object)> {
    scene
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| o.reflect.is_some_and(|r| !r.technique.is_planar()))
}

/// Every curved reflector's triangles (in the order of the scene's curved reflectors).
pub fn curved_triangles(scene: &Scene) -> Vec<(usize, Vec<Triangle>)> {
    curved_objects(scene)
        .map(|(object, o)| {
            let m = &o.mesh;
            let tris = m
                .indices
                .chunks_exact(3)
                .map(|t| {
                    let i = [t[0], t[1], t[2]].map(|i| i as usize);
                    Triangle {
                        p: i.map(|i| m.positions[i]),
                        n: i.map(|i| m.normals[i].normalize_or_zero()),
                    }
                })
                .collect();
            (object, tris)
        })
        .collect()
}

/// How far outside a curved reflector's triangles its programs may find a
/// reflection point: explosion maps accept one up to a quarter of a
/// triangle past its edges (`EXPLOSION_MARGIN`, `shaders/include/curved.glsl`),
/// so a quarter of the longest edge of any curved reflector's triangles.
pub fn reflection_point_slack(scene: &Scene) -> f32 {
    let longest = curved_objects(scene)
        .flat_map(|(_, o)| {
            let m = &o.mesh;
            m.indices.chunks_exact(3).map(move |t| {
                let p = [t[0], t[1], t[2]].map(|i| m.positions[i as usize]);
                (p[0] - p[1])
                    .length()
                    .max((p[1] - p[2]).length())
                    .max((p[2] - p[0]).length())
            })
        })
        .fold(0.0f32, f32::max);
    0.25 * longest
}

/// The curved-triangle buffer's bytes: six vec4 per triangle (corners,
/// then normals), as `include/curved.glsl` reads them; one zero triangle
/// when there are none (a texel buffer's view cannot be empty).
pub fn triangle_bytes(reflectors: &[(usize, Vec<Triangle>)]) -> Vec<u8> {
    let mut out = Vec::new();
    for t in reflectors.iter().flat_map(|(_, t)| t) {
        for v in t.p.iter().chain(&t.n) {
            for f in v.extend(0.0).to_array() {
                out.extend_from_slice(&f.to_le_bytes());
            }
        }
    }
    if out.is_empty() {
        out.resize(96, 0);
    }
    out
}

/// The portals of every curved reflector, whatever its technique: one per
/// sheet (`Object::sheets`: a part of one curvature sign, where a point has
/// one reflection point), each a piece of its own split off `pieces`, so
/// that the sheets of a gourd or a torus each show their own image and see
/// each other. Those whose technique draws virtual objects
/// ([`is_virtual_object`]) are the renderer's portals; `envmap` reflectors
/// are probes instead (`probe.rs`) and keep their portals for a switch of
/// technique.
pub fn curved_portals(scene: &Scene, pieces: &mut Vec<Piece>) -> Vec<Portal> {
    let scene_box = scene.bounds();
    let mut first = 0u32;
    let mut out = Vec::new();
    for (object, o) in curved_objects(scene) {
        let base = first;
        first += o.mesh.triangle_count() as u32;
        let Some(reflect) = o.reflect else { continue };
        let whole = pieces[object];
        // Last sheet first, so that each split leaves the object's own
        // piece holding the sheets before it, and finally the first.
        let mut sheets = Vec::with_capacity(o.sheets.len());
        for (k, sheet) in o.sheets.iter().enumerate().rev() {
            let piece = match k {
                0 => Some(object),
                _ => split_piece(pieces, whole, sheet.clone(), &[]),
            };
            sheets.push((piece.unwrap_or(object), sheet.clone()));
        }
        for (piece, sheet) in sheets.into_iter().rev() {
            let bounds = o.mesh.triangle_range(sheet.clone()).bounds();
            let centre = (bounds.0 + bounds.1) * 0.5;
            let near = ((bounds.1 - bounds.0).length() * 0.5).max(1e-4);
            // The far sphere reaches every corner of the scene's bounds.
            let far = corners(scene_box)
                .iter()
                .map(|c| (*c - centre).length())
                .fold(near * 2.0, f32::max);
            out.push(Portal {
                object,
                piece,
                transform: PortalTransform::Curved(CurvedReflector {
                    centre,
                    near,
                    far,
                    first: base + sheet.start as u32,
                    count: sheet.len() as u32,
                    map_size: reflect.resolution.unwrap_or(DEFAULT_MAP_SIZE),
                }),
                weight: scene.materials[o.material].reflectance,
                technique: Kind::Reflect(reflect.technique),
                two_sided: false,
                camera_only: false,
                internal: None,
                bounds,
                resolution: reflect.resolution,
            });
        }
    }
    out
}

/// Whether `kind` is drawn by virtual objects in a curved reflector.
pub fn is_virtual_object(kind: Kind) -> bool {
    use crate::scene::ReflectTechnique as R;
    matches!(
        kind,
        Kind::Reflect(R::Facets | R::Interpolated | R::Explosion)
    )
}
