#version 460
#extension GL_GOOGLE_include_directive : require
#define PLACEMENT_PASS
#include "scene_data.glsl"
#include "curved.glsl"
#include "curved_place.glsl"

// The placement pass: the subdivided vertices of the scene placed once for
// one `interpolated` or `explosion` view (the view at set 1's offset), on
// every core, before the main pass. llvmpipe runs vertex shaders on one
// thread, and this placement was most of a curved view's cost there.

layout(local_size_x = 64) in;

// The subdivided vertices: position, normal, uv (two RGBA32F texels each).
layout(set = 0, binding = 4) uniform samplerBuffer fine;

// pc.ids: y the first vertex of the run this dispatch places, z its end
// (through opaque(): scene_data.glsl says why).
void main() {
    uint i = gl_GlobalInvocationID.x + opaque(pc.ids.y);
    if (i >= opaque(pc.ids.z)) {
        return;
    }
    vec3 position = texelFetch(fine, int(2u * i)).xyz;
    Placement r = place_smooth(position, view.program.x == 3u);
    uint o = placed_index(i);
    placed[o] = vec4(r.image, r.front);
    placed[o + 1u] = vec4(r.shade_from, r.validity);
}
