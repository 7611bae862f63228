#version 460
#extension GL_GOOGLE_include_directive : require
#define CUSTOM_PUSH
#include "scene_data.glsl"
#include "shading.glsl"
#include "refraction.glsl"
#include "envmap.glsl"

// An object drawn through its cube map (set 2: the map, and for envmap-pixel
// the back-face pass's position and normal). pc.ids: x material, y mode
// (0 envmap reflection, 1 envmap-vertex, 2 envmap-pixel), z ior (float bits),
// w 1 while a reflection (bounce) is left.

layout(set = 2, binding = 0) uniform sampler2D env; // the six faces (envmap.glsl)
layout(set = 2, binding = 1) uniform sampler2D back_position;
layout(set = 2, binding = 2) uniform sampler2D back_normal;

layout(push_constant) uniform Probe {
    uvec4 ids;
    vec4 centre; // xyz: the cube map's centre
} pc;
#define SURFACE_OWN
#include "surface.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec3 in_refracted;

layout(location = 0) out vec4 out_color;

// Where the refracted ray leaves a solid (envmap-pixel, two interfaces, in
// the spirit of Wyman's image-space refraction): the back surface behind this
// pixel gives the thickness; the exit is the back surface found where the
// refracted ray has gone that far. Returns false where no back face is seen
// (a sliver at the silhouette); else `exit` and its outward normal `n_out`.
bool find_exit(vec3 p, vec3 t1, out vec3 exit, out vec3 n_out) {
    ivec2 size = textureSize(back_position, 0);
    // First guess: the back surface straight behind this pixel.
    vec4 back = texelFetch(back_position, ivec2(gl_FragCoord.xy), 0);
    n_out = texelFetch(back_normal, ivec2(gl_FragCoord.xy), 0).xyz;
    exit = back.xyz;
    if (back.w == 0.0) {
        return false;
    }
    // Better: go along the refracted ray as far as the current exit guess is
    // from the entry, and take the back surface found at that point's pixel;
    // three rounds (the chord a refracted ray crosses is longer than the
    // view ray's, most of all near the silhouette).
    for (int i = 0; i < 3; ++i) {
        vec4 clip = views[0].clip_from_world * vec4(p + t1 * distance(exit, p), 1.0);
        if (clip.w <= 0.0) {
            break;
        }
        vec2 ndc = clip.xy / clip.w;
        ivec2 px = ivec2(vec2(0.5 * (ndc.x + 1.0), 0.5 * (1.0 - ndc.y)) * vec2(size));
        if (any(lessThan(px, ivec2(0))) || any(greaterThanEqual(px, size))) {
            break;
        }
        vec4 b = texelFetch(back_position, px, 0);
        if (b.w == 0.0) {
            break;
        }
        exit = b.xyz;
        n_out = texelFetch(back_normal, px, 0).xyz;
    }
    return true;
}

// The colour a ray `t1` inside the solid brings through the interface it
// meets at `from_centre` (relative to the map's centre; `n_out` the outward
// normal there). The interface is a refractor's back face, from `ior` into
// air (SCENE_FORMAT.md), which adds no local colour: the transmitted light is
// tinted by `transmittance` and weighted by that interface's Fresnel term,
// and the internally mirrored ray adds `reflectance` times what it sees. That
// ray is looked up as leaving the solid at once (it would cross the solid
// again), as under total internal reflection, where it is what the
// transmitted term follows (F = 1 with fresnel).
vec3 leaving(vec3 from_centre, vec3 t1, vec3 n_out, float ior, bool bounce_left, vec3 T, vec3 R) {
    vec3 t2 = refract(t1, -n_out, ior);
    bool tir = dot(t2, t2) == 0.0;
    vec3 inside = reflect(t1, -n_out);
    vec3 internal = (tir || bounce_left) ? env_along(env, from_centre, inside) : vec3(0.0);
    vec3 outside = tir ? internal : env_along(env, from_centre, normalize(t2));
    if (surface_flags.x != 0u) {
        float F = tir ? 1.0 : fresnel_dielectric(dot(t1, n_out), ior, 1.0);
        return T * (1.0 - F) * outside + (bounce_left ? R * F * internal : vec3(0.0));
    }
    return T * outside + (bounce_left ? R * internal : vec3(0.0));
}

// The colour the refracted ray t1 brings from the solid's far side: it
// leaves where find_exit says.
vec3 through_solid(vec3 p, vec3 t1, float ior, bool bounce_left, vec3 T, vec3 R) {
    vec3 exit;
    vec3 n_out;
    if (!find_exit(p, t1, exit, n_out)) {
        // A sliver at the silhouette: no exit to refract at; the ray still
        // leaves through one, so it is tinted once more.
        return T * env_along(env, p - pc.centre.xyz, t1);
    }
    return leaving(exit - pc.centre.xyz, t1, n_out, ior, bounce_left, T, R);
}

void main() {
    Material m = surface_material();
    uint mode = opaque(pc.ids.y);
    float ior = uintBitsToFloat(pc.ids.z);
    bool bounce_left = opaque(pc.ids.w) != 0u;
    vec3 eye = surface_eye();
    vec3 N = normalize(in_normal);
    vec3 incident = normalize(in_position - eye);
    vec3 x0 = in_position - pc.centre.xyz;
    vec3 T = surface_transmittance.rgb;
    vec3 R = surface_reflectance.rgb;
    if (!gl_FrontFacing) {
        // A refractor's back face, seen only from inside it (the technique
        // draws back faces only when the eye may be inside): the eye ray
        // leaves the medium here, with either technique.
        out_color = vec4(leaving(x0, incident, N, ior, bounce_left, T, R), 1.0);
        return;
    }
    vec3 c = local_color(m, in_position, N, in_uv, eye);
    vec3 mirrored = bounce_left ? env_along(env, x0, reflect(incident, N)) : vec3(0.0);
    if (mode == 0u) {
        out_color = vec4(c + surface_reflectance.rgb * mirrored, 1.0);
        return;
    }
    vec3 refracted;
    if (mode == 1u) {
        // The classic technique: the interpolated refracted eye ray is the
        // lookup direction, the surroundings taken as infinitely far.
        refracted = env_at(env, normalize(in_refracted)).rgb;
    } else {
        vec3 t1 = refract(incident, N, 1.0 / ior);
        // No refracted ray (an ior below 1): the refracted term follows the
        // mirrored ray, bounce or none (SCENE_FORMAT.md).
        refracted = dot(t1, t1) == 0.0 ? env_along(env, x0, reflect(incident, N))
                                       : through_solid(in_position, t1, ior, bounce_left, T, R);
    }
    float cos_i = clamp(-dot(incident, N), 0.0, 1.0);
    if (surface_flags.x != 0u) {
        float F = fresnel_dielectric(cos_i, 1.0, ior);
        c += T * (1.0 - F) * refracted + R * F * mirrored;
    } else {
        c += T * refracted + R * mirrored;
    }
    out_color = vec4(c, 1.0);
}
