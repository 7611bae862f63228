// The draw's material and the eye it is shaded from, read once per vertex and
// handed to the fragment shader as flat inputs (after scene_data.glsl).
//
// Why not read them in the fragment shader: llvmpipe (Mesa 22) loads a
// storage buffer, and a uniform buffer at an index it cannot know, lane by
// lane in every fragment, even where every lane reads the same word. The
// material (`materials[pc.ids.x]`) and the view's eye (`view.eye`) were a
// quarter of facing_mirrors' main pass; a flat input costs the rasterizer one
// copy per triangle (docs/performance.md). The values are the same bits, so
// the images are too.
//
// A vertex shader defines SURFACE_VERTEX before including this file and
// calls `pass_surface()`; a fragment shader calls `surface_material()` and
// `surface_eye()`.

#ifdef SURFACE_VERTEX
#define SURFACE_IO flat out
#else
#define SURFACE_IO flat in
#endif

// Locations 8 and up, clear of every program's own varyings.
layout(location = 8) SURFACE_IO vec4 surface_diffuse;
layout(location = 9) SURFACE_IO vec4 surface_specular;
layout(location = 10) SURFACE_IO vec4 surface_emissive;
layout(location = 11) SURFACE_IO vec4 surface_reflectance;
layout(location = 12) SURFACE_IO vec4 surface_transmittance;
layout(location = 13) SURFACE_IO uvec4 surface_flags;
// xyz: the view's eye; w: 1 when alpha stores the distance from it.
layout(location = 14) SURFACE_IO vec4 surface_view_eye;

#ifdef SURFACE_VERTEX
void pass_surface() {
    Material m = materials[pc.ids.x];
    surface_diffuse = m.diffuse;
    surface_specular = m.specular;
    surface_emissive = m.emissive;
    surface_reflectance = m.reflectance;
    surface_transmittance = m.transmittance;
    surface_flags = m.flags;
    surface_view_eye = vec4(view.eye.xyz, view.program.y != 0u ? 1.0 : 0.0);
}
#else
Material surface_material() {
    return Material(surface_diffuse, surface_specular, surface_emissive,
                    surface_reflectance, surface_transmittance, surface_flags);
}

vec3 surface_eye() { return surface_view_eye.xyz; }

// Cube-map passes keep each surface's distance from the centre in alpha.
float surface_alpha(vec3 p) {
    return surface_view_eye.w != 0.0 ? distance(p, surface_view_eye.xyz) : 1.0;
}
#endif
