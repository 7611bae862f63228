#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_data.glsl"
#include "shading.glsl"
#include "surface.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec4 out_color;

void main() {
    Material m = surface_material();
    out_color = vec4(local_color(m, in_position, in_normal, in_uv, surface_eye()),
                     surface_alpha(in_position));
}
