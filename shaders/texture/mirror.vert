#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_data.glsl"
#define SURFACE_VERTEX
#define SURFACE_OWN
#include "surface.glsl"

// A texture-mapped mirror: besides the usual varyings, the projective texture
// coordinate bias × projection × view × p of the main camera, divided per
// fragment, so each fragment looks up its own window position in the image of
// the virtual scene.

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 out_position;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
layout(location = 3) out vec4 out_projective;

out gl_PerVertex {
    vec4 gl_Position;
    float gl_ClipDistance[1];
};

// NDC [-1, 1] to texture [0, 1]; y flips because NDC y = +1 is the image's top row.
const mat4 BIAS = mat4(
    0.5, 0.0, 0.0, 0.0,
    0.0, -0.5, 0.0, 0.0,
    0.0, 0.0, 1.0, 0.0,
    0.5, 0.5, 0.0, 1.0);

void main() {
    pass_surface();
    out_position = in_position;
    out_normal = in_normal;
    out_uv = in_uv;
    gl_Position = views[0].clip_from_world * vec4(in_position, 1.0);
    out_projective = BIAS * gl_Position;
    gl_ClipDistance[0] = dot(vec4(in_position, 1.0), views[0].clip_plane);
}
