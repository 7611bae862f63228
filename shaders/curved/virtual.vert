#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_data.glsl"
#define SURFACE_VERTEX
#include "surface.glsl"
#include "curved.glsl"
#include "curved_place.glsl"

// The curved vertex programs: every scene vertex moves to where the eye sees
// it in a curved reflector (view.program.x: 2 facets, 3 interpolated,
// 4 explosion). Mirrors seen inside the reflection apply first (view.pre).
// Shaded by refraction/exact.frag from each vertex's own reflection point.

layout(location = 0) in vec3 in_position;  // world space
layout(location = 1) in vec3 in_normal;    // world space
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 out_position;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
layout(location = 3) out vec3 out_eye;     // where this vertex is shaded from

out gl_PerVertex {
    vec4 gl_Position;
    // 0: the view's clip plane; 1: in front of the reflection plane;
    // 2-4 (facets): inside the eye's pyramid through the facet;
    // 2 (interpolated, explosion): the vertex has a reflection point.
    float gl_ClipDistance[5];
};

void main() {
    pass_surface();
    out_position = in_position;
    out_normal = in_normal;
    out_uv = in_uv;
    vec3 p = (views[0].pre * vec4(in_position, 1.0)).xyz;
    vec3 eye = views[0].params0.xyz;
    vec3 image = p;
    vec3 shade_from = eye;
    float front = -1.0;
    vec3 edges = vec3(1.0);
    if (view.program.x == 2u) {
        // One instance per facet, a planar mirror clipped to its triangle.
        Tri t = load_tri(views[0].curved.x + uint(gl_InstanceIndex));
        vec3 n = safe_normalize(cross(t.p[1] - t.p[0], t.p[2] - t.p[0]));
        image = p - 2.0 * dot(p - t.p[0], n) * n;
        shade_from = eye - 2.0 * dot(eye - t.p[0], n) * n;
        // A facet turned away from the eye shows nothing.
        front = dot(eye - t.p[0], n) > 0.0 ? dot(p - t.p[0], n) : -1.0;
        for (uint i = 0u; i < 3u; i++) {
            vec3 a = t.p[i], b = t.p[(i + 1u) % 3u], c = t.p[(i + 2u) % 3u];
            vec3 m = cross(a - eye, b - eye);
            m = dot(m, c - eye) < 0.0 ? -m : m;
            edges[i] = dot(m, image - eye);
        }
    } else {
        // Placed by the placement pass before the main pass.
        uint o = placed_index(uint(gl_VertexIndex));
        vec4 a = texelFetch(placed, int(o));
        vec4 b = texelFetch(placed, int(o + 1u));
        image = a.xyz;
        front = a.w;
        shade_from = b.xyz;
        edges.x = b.w;
    }
    gl_Position = views[0].clip_from_world * vec4(image, 1.0);
    out_eye = (views[0].pre_inverse * vec4(shade_from, 1.0)).xyz;
    gl_ClipDistance[0] = dot(vec4(in_position, 1.0), views[0].clip_plane);
    gl_ClipDistance[1] = front;
    gl_ClipDistance[2] = edges.x;
    gl_ClipDistance[3] = edges.y;
    gl_ClipDistance[4] = edges.z;
}
