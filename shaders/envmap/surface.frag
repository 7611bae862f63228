#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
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

// What a pixel of the surface shows, through at most three marches along
// the cube map (env_along), each run at most once, in one loop that is not
// unrolled. llvmpipe inlines every call, and with a call per case (the
// mirrored ray; the ray that follows it where there is no refracted ray;
// the sliver; the exit interface's internally mirrored and transmitted
// rays, once for back faces and once for front faces) the program held
// seven marches of nine lookups each: slow to compile (45-67 ms for this
// pipeline) and slower to run than the loop (docs/performance.md, change
// 34). The arithmetic of each case is what it was, term for term.
//
// The exit interface is a refractor's back face, from `ior` into air
// (docs/scene-format.md), which adds no local colour: the transmitted light is
// tinted by `transmittance` and weighted by that interface's Fresnel term,
// and the internally mirrored ray adds `reflectance` times what it sees.
// That ray is looked up as leaving the solid at once (it would cross the
// solid again), as under total internal reflection, where it is what the
// transmitted term follows (F = 1 with fresnel).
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
    // The interface the ray leaves the solid through (`exits`): where it is
    // (relative to the map's centre), the ray inside and the outward normal.
    bool exits = false;
    vec3 from_centre = x0;
    vec3 t_in = incident;
    vec3 n_out = N;
    // A sliver at the silhouette (envmap-pixel): no exit to refract at; the
    // refracted ray still leaves through one, so it is tinted once more.
    bool sliver = false;
    vec3 c = vec3(0.0);
    vec3 t1 = vec3(0.0);
    vec3 refracted = vec3(0.0);
    // March a: the mirrored ray, where a reflection is left (and where no
    // refracted ray exists, which follows it).
    bool want_mirrored = false;
    if (!gl_FrontFacing) {
        // A refractor's back face, seen only from inside it (the technique
        // draws back faces only when the eye may be inside): the eye ray
        // leaves the medium here, with either technique.
        exits = true;
    } else {
        c = local_color(m, in_position, N, in_uv, eye);
        want_mirrored = bounce_left;
        if (mode == 1u) {
            // The classic technique: the interpolated refracted eye ray is
            // the lookup direction, the surroundings taken as infinitely far.
            refracted = env_at(env, normalize(in_refracted)).rgb;
        } else if (mode == 2u) {
            t1 = refract(incident, N, 1.0 / ior);
            if (dot(t1, t1) == 0.0) {
                // No refracted ray (an ior below 1): the refracted term
                // follows the mirrored ray, bounce or none (docs/scene-format.md).
                want_mirrored = true;
            } else {
                vec3 exit;
                if (find_exit(in_position, t1, exit, n_out)) {
                    exits = true;
                    from_centre = exit - pc.centre.xyz;
                    t_in = t1;
                } else {
                    sliver = true;
                }
            }
        }
    }
    vec3 t2 = vec3(0.0);
    bool tir = false;
    vec3 inside = vec3(0.0);
    if (exits) {
        t2 = refract(t_in, -n_out, ior);
        tir = dot(t2, t2) == 0.0;
        inside = reflect(t_in, -n_out);
    }
    // March b: the internally mirrored ray; march c: the transmitted ray, or
    // the sliver's refracted one.
    bool want_internal = exits && (tir || bounce_left);
    bool want_outside = (exits && !tir) || sliver;
    vec3 seen[3] = vec3[3](vec3(0.0), vec3(0.0), vec3(0.0));
    [[dont_unroll]] for (int i = 0; i < 3; ++i) {
        bool wanted = i == 0 ? want_mirrored : (i == 1 ? want_internal : want_outside);
        if (wanted) {
            vec3 origin = i == 0 ? x0 : (i == 1 ? from_centre : (sliver ? x0 : from_centre));
            vec3 d = i == 0 ? reflect(incident, N)
                            : (i == 1 ? inside : (sliver ? t1 : normalize(t2)));
            seen[i] = env_along(env, origin, d);
        }
    }
    vec3 leaving = vec3(0.0);
    if (exits) {
        vec3 internal = seen[1];
        vec3 outside = tir ? internal : seen[2];
        if (surface_flags.x != 0u) {
            float F = tir ? 1.0 : fresnel_dielectric(dot(t_in, n_out), ior, 1.0);
            leaving = T * (1.0 - F) * outside + (bounce_left ? R * F * internal : vec3(0.0));
        } else {
            leaving = T * outside + (bounce_left ? R * internal : vec3(0.0));
        }
    }
    if (!gl_FrontFacing) {
        out_color = vec4(leaving, 1.0);
        return;
    }
    vec3 mirrored = bounce_left ? seen[0] : vec3(0.0);
    if (mode == 0u) {
        out_color = vec4(c + surface_reflectance.rgb * mirrored, 1.0);
        return;
    }
    if (mode == 2u) {
        refracted = dot(t1, t1) == 0.0 ? seen[0] : (sliver ? T * seen[2] : leaving);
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
