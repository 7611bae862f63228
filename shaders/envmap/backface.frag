#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_data.glsl"
// Unused here; declared so that every output of base/scene.vert, which
// this pass draws with, has its input (the validation layer warns otherwise).
#include "surface.glsl"

// envmap-pixel's first pass: the refractor's back faces (front faces culled),
// nearest first, storing where the far surface is and its outward normal.

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec4 out_back_position; // xyz; w = 1 where there is one
layout(location = 1) out vec4 out_back_normal;   // xyz, outward

void main() {
    out_back_position = vec4(in_position, 1.0);
    out_back_normal = vec4(normalize(in_normal), 1.0);
}
