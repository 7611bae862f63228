#version 460
#extension GL_GOOGLE_include_directive : require
#define CUSTOM_PUSH
#include "scene_data.glsl"
#include "curved.glsl"

// One explosion map of a curved view: each reflector triangle drawn where
// its corners' reflected eye rays meet the map's sphere. No vertex buffer:
// vertex i is corner i % 3 of triangle i / 3 of the view's reflector.

layout(push_constant) uniform Push {
    uvec4 ids;   // y: 0 the near map (radius params0.w), 1 the far map (params1.w)
} pc;

layout(location = 0) flat out uint out_id;

void main() {
    uint tri = uint(gl_VertexIndex) / 3u;
    uint corner = uint(gl_VertexIndex) % 3u;
    Tri t = load_tri(views[0].curved.x + tri);
    vec3 eye = views[0].params0.xyz;
    vec3 centre = views[0].params1.xyz;
    float radius = opaque(pc.ids.y) == 0u ? views[0].params0.w : views[0].params1.w;
    mat3 frame = map_frame(centre, eye);
    vec2 st[3];
    bool facing = false;
    for (uint i = 0u; i < 3u; i++) {
        facing = facing || dot(t.p[i] - eye, t.n[i]) < 0.0;
        vec3 hit = sphere_exit(t.p[i], reflected_direction(eye, t.p[i], t.n[i]), centre, radius);
        st[i] = map_coords(safe_normalize(hit - centre) * frame);
    }
    // Left out: turned away at every corner, or wrapping round the pole.
    bool wraps = distance(st[0], st[1]) > 0.5 || distance(st[1], st[2]) > 0.5
              || distance(st[2], st[0]) > 0.5;
    out_id = tri + 1u;
    if (!facing || wraps) {
        gl_Position = vec4(-2.0, -2.0, 0.5, 1.0);  // degenerate, outside
        return;
    }
    // Nearest reflection point to the eye wins; d / (d + radius) keeps depth in [0, 1).
    float d = length(t.p[corner] - eye);
    // The viewport is flipped (NDC y = +1 is row 0), so row = t * size.
    vec2 s = st[corner];
    gl_Position = vec4(2.0 * s.x - 1.0, 1.0 - 2.0 * s.y, d / (d + radius), 1.0);
}
