#version 460
#extension GL_GOOGLE_include_directive : require
#define CUSTOM_PUSH
#include "scene_data.glsl"

// An object drawn through its cube map. gl_Position is computed exactly as in
// base/scene.vert. For `envmap-vertex` the eye ray refracted at each vertex
// (exact Snell vector, pc.ids.z = ior bits) is interpolated across the triangle.

// The same push block as envmap/surface.frag.
layout(push_constant) uniform Probe {
    uvec4 ids;
    vec4 centre;
} pc;
#define SURFACE_VERTEX
#define SURFACE_OWN
#include "surface.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 out_position;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
layout(location = 3) out vec3 out_refracted;

out gl_PerVertex {
    vec4 gl_Position;
    float gl_ClipDistance[1];
};

void main() {
    pass_surface();
    out_position = in_position;
    out_normal = in_normal;
    out_uv = in_uv;
    gl_Position = views[0].clip_from_world * vec4(in_position, 1.0);
    gl_ClipDistance[0] = dot(vec4(in_position, 1.0), views[0].clip_plane);
    float ior = uintBitsToFloat(pc.ids.z);
    vec3 incident = normalize(in_position - views[0].eye.xyz);
    vec3 n = normalize(in_normal);
    vec3 t = refract(incident, n, 1.0 / ior);
    out_refracted = dot(t, t) > 0.0 ? t : reflect(incident, n);
}
