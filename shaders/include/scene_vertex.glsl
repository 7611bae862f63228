// The scene's vertex program: base/scene.vert, and refraction/surface.vert,
// which defines SURFACE_OWN first (surface.glsl) for a fragment shader that
// reads the whole material. Two programs because the validation layer warns
// about outputs no fragment shader reads.
#include "scene_data.glsl"
#define SURFACE_VERTEX
#include "surface.glsl"

layout(location = 0) in vec3 in_position;  // world space
layout(location = 1) in vec3 in_normal;    // world space
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 out_position;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;

out gl_PerVertex {
    vec4 gl_Position;
    float gl_ClipDistance[1];
};
// No `invariant gl_Position`: Mesa 22 warns about glslang's decoration of it.
// The depth pre-pass and the colour pass both run this same shader, which
// gives identical depths in practice.

void main() {
    pass_surface();
    out_position = in_position;
    out_normal = in_normal;
    out_uv = in_uv;
    gl_Position = views[0].clip_from_world * vec4(in_position, 1.0);
    gl_ClipDistance[0] = dot(vec4(in_position, 1.0), views[0].clip_plane);
}
