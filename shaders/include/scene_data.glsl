// Resources shared by every pass that draws the scene. `Material` and
// `ViewData` are generated from src/render/layouts.rs; the `Frame` buffer is
// written by `frame_bytes` in src/render/gpu_data.rs.

#include "layouts.glsl"

#define MAX_TEXTURES 16

struct Light {
    vec4 position;   // xyz: position (point) or travel direction (directional); w: 1 point, 0 directional
    vec4 radiance;   // rgb: color * intensity
};

layout(std430, set = 0, binding = 0) readonly buffer Frame {
    uvec4 counts;        // y: subdivided vertex count; w: 0 (view_index)
} frame;

layout(std430, set = 0, binding = 1) readonly buffer Materials {
    Material materials[];
};

layout(set = 0, binding = 2) uniform sampler2D textures[MAX_TEXTURES];

// The view this draw sees the scene through, at the draw's dynamic offset.
//
// It is read through an index the compiler cannot know (always 0, from the
// Frame buffer) on purpose: lavapipe (Mesa 22.x) "inlines" uniform-buffer
// values that decide branches and loops, and compiles a new shader variant at
// every bind whose values differ, without caching or freeing it. With `view`
// read directly, each curved view recompiled the curved vertex program: the
// showcase took 15 s instead of 5 s and `mirage bench` on a curved reflector
// grew by 13 MB a frame until the process was killed. Loads at an unknown
// offset are never inlined (docs/performance.md).
//
// So `view` is only for the values that decide a branch or bound a loop
// (`program.x`, `curved.y`). Everything else is read as `views[0]`: at an
// index it cannot know, llvmpipe loads a uniform buffer lane by lane, one
// scalar at a time, in every vertex; at index 0 it loads it once for all
// lanes, and a value that decides no branch is never inlined (the fragment
// shaders' `surface_eye()` has always read it so). The matrices of the
// vertex programs read lane by lane were a tenth of the showcase's main
// pass (change 28 in docs/performance.md).
layout(std140, set = 1, binding = 0) uniform Views {
    ViewData views[1];
};
uint view_index() { return frame.counts.w; }

// A push-constant value that decides a branch, hidden from the same inlining
// (push constants are a uniform buffer to lavapipe, changed at every draw).
uint opaque(uint x) { return x | frame.counts.w; }
#define view views[view_index()]

// A shader with a larger push block of its own defines CUSTOM_PUSH first.
#ifndef CUSTOM_PUSH
layout(push_constant) uniform Push {
    uvec4 ids;             // x: material index
} pc;
#endif
