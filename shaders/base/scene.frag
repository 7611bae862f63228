#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_data.glsl"
#include "shading.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec4 out_color;

void main() {
    Material m = materials[pc.ids.x];
    // Cube-map passes keep each surface's distance from the centre in alpha.
    float alpha = view.program.y != 0u ? distance(in_position, view.eye.xyz) : 1.0;
    out_color = vec4(local_color(m, in_position, in_normal, in_uv, view.eye.xyz), alpha);
}
