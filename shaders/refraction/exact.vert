#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_data.glsl"
#define SURFACE_VERTEX
#include "surface.glsl"
#include "refraction.glsl"

// The RefractExact vertex program: every vertex behind the interface moves to
// where the eye sees it through the plane (params0: a point of the plane and
// eta; params1: its normal on the eye's side). Mirrors seen inside the
// refraction apply first (view.pre).

layout(location = 0) in vec3 in_position;  // world space
layout(location = 1) in vec3 in_normal;    // world space
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 out_position;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
layout(location = 3) out vec3 out_eye;     // where this vertex is shaded from

out gl_PerVertex {
    vec4 gl_Position;
    float gl_ClipDistance[1];
};

void main() {
    pass_surface();
    out_position = in_position;
    out_normal = in_normal;
    out_uv = in_uv;
    vec3 p = (views[0].pre * vec4(in_position, 1.0)).xyz;
    vec3 crossing;
    vec3 moved = refract_exact_point(views[0].eye.xyz, p, views[0].params0.xyz, views[0].params1.xyz,
                                     views[0].params0.w, crossing);
    gl_Position = views[0].clip_from_world * vec4(moved, 1.0);
    // The light reaching the eye leaves the point towards its crossing.
    out_eye = (views[0].pre_inverse * vec4(crossing == p ? views[0].eye.xyz : crossing, 1.0)).xyz;
    gl_ClipDistance[0] = dot(vec4(in_position, 1.0), views[0].clip_plane);
}
