#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_data.glsl"
#include "shading.glsl"
#include "refraction.glsl"
#define SURFACE_OWN
#include "surface.glsl"

// A planar refractor's surface, where the camera sees it: local colour (from
// its front only), plus the refracted and the reflected scene — each drawn
// beforehand into a frame-sized image, read back at this very pixel — with
// the scene format's weights, per pixel: Fresnel, and total internal
// reflection (which sends the refracted term along the mirrored ray: the
// internally reflected image, drawn with every bounce still left, since
// that redirection counts none).
//
// pc.ids: x material, y 1 when the reflected image exists (bounces > 0),
// z the ior (float bits; the renderer's, which the viewer can change),
// w 1 when the internally reflected image exists (no Fresnel, the eye in
// the medium).

layout(set = 2, binding = 0) uniform sampler2D refracted;
layout(set = 2, binding = 1) uniform sampler2D reflected;
layout(set = 2, binding = 2) uniform sampler2D internally;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec4 out_color;

void main() {
    Material m = surface_material();
    float ior = uintBitsToFloat(pc.ids.z);
    vec3 eye = surface_eye();
    vec3 N = normalize(in_normal);
    bool front = dot(eye - in_position, N) > 0.0;
    vec3 n = front ? N : -N;
    float n1 = front ? 1.0 : ior;
    float n2 = front ? ior : 1.0;
    vec3 incident = normalize(in_position - eye);
    float cos_i = clamp(-dot(incident, n), 0.0, 1.0);
    bool tir = (n1 / n2) * (n1 / n2) * (1.0 - cos_i * cos_i) > 1.0;
    vec3 T = surface_transmittance.rgb;
    vec3 R = surface_reflectance.rgb;
    bool internal = opaque(pc.ids.w) != 0u;
    vec3 through;  // weight of the refracted image
    vec3 mirrored; // weight of the reflected image
    vec3 inside = vec3(0.0); // weight of the internally reflected image
    if (surface_flags.x != 0u) {
        float F = fresnel_dielectric(cos_i, n1, n2);
        through = T * (1.0 - F);
        mirrored = R * F;
    } else {
        through = tir ? vec3(0.0) : T;
        // The internal image exists wherever TIR can happen (the eye in
        // the medium); should it be missing, the reflected one stands in.
        inside = tir && internal ? T : vec3(0.0);
        mirrored = R + (tir && !internal ? T : vec3(0.0));
    }
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec3 c = front ? local_color(m, in_position, N, in_uv, eye) : vec3(0.0);
    c += through * texelFetch(refracted, pixel, 0).rgb;
    if (opaque(pc.ids.y) != 0u) {
        c += mirrored * texelFetch(reflected, pixel, 0).rgb;
    }
    if (internal) {
        c += inside * texelFetch(internally, pixel, 0).rgb;
    }
    out_color = vec4(c, 1.0);
}
