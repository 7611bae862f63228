#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_data.glsl"
#include "shading.glsl"
#define SURFACE_OWN
#include "surface.glsl"

layout(set = 2, binding = 0) uniform sampler2D reflection;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_projective;

layout(location = 0) out vec4 out_color;

void main() {
    Material m = surface_material();
    vec3 local = local_color(m, in_position, in_normal, in_uv, surface_eye());
    // The per-fragment divide: the mirror's outline clips the reflection.
    vec3 reflected = texture(reflection, in_projective.xy / in_projective.w).rgb;
    out_color = vec4(local + surface_reflectance.rgb * reflected, 1.0);
}
