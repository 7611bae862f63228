// The draw's material, read once per vertex and handed to the fragment
// shader as flat inputs, and the eye it is shaded from, read at a constant
// index (after scene_data.glsl).
//
// Why not read them in the fragment shader: llvmpipe (Mesa 22) loads a
// storage buffer, and a uniform buffer at an index it cannot know, lane by
// lane in every fragment, even where every lane reads the same word. The
// material (`materials[pc.ids.x]`) and the view's eye (`view.eye`) were a
// quarter of facing_mirrors' main pass (docs/performance.md). The values are
// the same bits, so the images are too.
//
// A vertex shader defines SURFACE_VERTEX before including this file and
// calls `pass_surface()`; a fragment shader calls `surface_material()` and
// `surface_eye()`.

#ifdef SURFACE_VERTEX
#define SURFACE_IO flat out
#else
#define SURFACE_IO flat in
#endif

// Locations 8 and up, clear of every program's own varyings. Only what the
// local shading reads: each flat input is a copy per triangle in the
// rasterizer's setup, which the vertex-bound curved views pay for.
layout(location = 8) SURFACE_IO vec4 surface_diffuse;
layout(location = 9) SURFACE_IO vec4 surface_specular;
// rgb: emissive; w: 1 when alpha stores the distance from the eye.
layout(location = 10) SURFACE_IO vec4 surface_emissive;

// SURFACE_OWN: the rest of the material too, for the surfaces that reflect
// or transmit (texture/mirror, refraction/surface, envmap/surface). llvmpipe
// has no scalar load of a storage buffer in a fragment shader, even at an
// index every lane shares: `materials[pc.ids.x]` there was a quarter to a
// third of the texture technique's and the refractors' main pass
// (docs/performance.md, change 24). Only the vertex programs of those
// surfaces define it: the validation layer warns about unread outputs.
#ifdef SURFACE_OWN
layout(location = 11) SURFACE_IO vec4 surface_reflectance;
layout(location = 12) SURFACE_IO vec4 surface_transmittance;
layout(location = 13) SURFACE_IO uvec4 surface_flags;
#endif

#ifdef SURFACE_VERTEX
void pass_surface() {
    Material m = materials[pc.ids.x];
    surface_diffuse = m.diffuse;
    surface_specular = m.specular;
    // A select, not a branch: read at index 0 (scene_data.glsl says why).
    surface_emissive = vec4(m.emissive.rgb, views[0].program.y != 0u ? 1.0 : 0.0);
#ifdef SURFACE_OWN
    surface_reflectance = m.reflectance;
    surface_transmittance = m.transmittance;
    surface_flags = m.flags;
#endif
}
#else
// The draw's material as local_color reads it: diffuse, specular and
// emissive (reflectance, transmittance and flags are zero; a surface that
// needs them defines SURFACE_OWN and reads its flat inputs).
Material surface_material() {
    return Material(surface_diffuse, surface_specular, vec4(surface_emissive.rgb, 0.0),
                    vec4(0.0), vec4(0.0), uvec4(0u));
}

// The view's eye. Read at index 0 of the view buffer, which a fragment
// shader may: it decides no branch there, so lavapipe inlines nothing.
vec3 surface_eye() { return views[0].eye.xyz; }

// Cube-map passes keep each surface's distance from the centre in alpha.
float surface_alpha(vec3 p) {
    return surface_emissive.w != 0.0 ? distance(p, surface_eye()) : 1.0;
}
#endif
