#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_data.glsl"
#include "curved.glsl"

// The curved vertex programs: every scene vertex moves to where the eye sees
// it in a curved reflector (view.program.x: 2 facets, 3 interpolated,
// 4 explosion). Mirrors seen inside the reflection apply first (view.pre).
// Shaded by refraction/exact.frag from each vertex's own reflection point.

layout(location = 0) in vec3 in_position;  // world space
layout(location = 1) in vec3 in_normal;    // world space
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 out_position;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
layout(location = 3) out vec3 out_eye;     // where this vertex is shaded from

out gl_PerVertex {
    vec4 gl_Position;
    // 0: the view's clip plane; 1: in front of the reflection plane;
    // 2-4 (facets): inside the eye's pyramid through the facet;
    // 2 (interpolated, explosion): the vertex has a reflection point.
    float gl_ClipDistance[5];
};

// `interpolated`: every triangle tried.
Candidate brute_force(vec3 eye, vec3 p) {
    Candidate best = no_candidate();
    for (uint i = 0u; i < view.curved.y; i++) {
        best = better(best, solve_triangle(load_tri(view.curved.x + i), eye, p), eye, p);
    }
    return best;
}

uint map_texel(uint which, vec2 st) {
    uint size = view.curved.w;
    uvec2 xy = uvec2(clamp(floor(st * float(size)), vec2(0.0), vec2(float(size - 1u))));
    return map_texels[view.curved.z + which * size * size + xy.y * size + xy.x];
}

// Looks map `m` up (lookup() in optics/explosion.rs): first in P's direction
// from the centre, then where the ray from the reflection point found to P
// meets the map's sphere, which is what the map is indexed by.
Candidate map_lookup(uint m, vec3 eye, vec3 p) {
    vec3 centre = view.params1.xyz;
    float radius = m == 0u ? view.params0.w : view.params1.w;
    mat3 frame = map_frame(centre, eye);
    vec3 u = safe_normalize(p - centre);
    Candidate c = no_candidate();
    uint last = 0u;
    for (uint k = 0u; k < MAP_LOOKUPS; k++) {
        uint id = map_texel(m, map_coords(u * frame));
        // The same triangle again gives the same candidate and the same next
        // lookup: every lookup left would repeat this one.
        if (id == 0u || id == last) {
            break;
        }
        last = id;
        Candidate next = solve_triangle(load_tri(view.curved.x + id - 1u), eye, p);
        if (!next.found) {
            break;
        }
        c = next;
        vec3 hit = sphere_exit(c.point, safe_normalize(p - c.point), centre, radius);
        u = safe_normalize(hit - centre);
    }
    return c;
}

// `explosion`: the triangle each of the two maps holds for P, the one that
// reflects P where only one does, else the two blended by P's distance.
Candidate explosion(vec3 eye, vec3 p) {
    vec3 centre = view.params1.xyz;
    Candidate c[2];
    c[0] = map_lookup(0u, eye, p);
    c[1] = map_lookup(1u, eye, p);
    if (!c[0].found || !c[1].found || good(c[0], eye, p) != good(c[1], eye, p)) {
        return better(c[0], c[1], eye, p);
    }
    float w = clamp((length(p - centre) - view.params0.w)
                    / max(view.params1.w - view.params0.w, 1e-6), 0.0, 1.0);
    Candidate b = c[0];
    b.image = mix(c[0].image, c[1].image, w);
    b.point = mix(c[0].point, c[1].point, w);
    b.normal = safe_normalize(mix(c[0].normal, c[1].normal, w));
    return b;
}

void main() {
    out_position = in_position;
    out_normal = in_normal;
    out_uv = in_uv;
    vec3 p = (view.pre * vec4(in_position, 1.0)).xyz;
    vec3 eye = view.params0.xyz;
    vec3 image = p;
    vec3 shade_from = eye;
    float front = -1.0;
    vec3 edges = vec3(1.0);
    if (view.program.x == 2u) {
        // One instance per facet, a planar mirror clipped to its triangle.
        Tri t = load_tri(view.curved.x + uint(gl_InstanceIndex));
        vec3 n = safe_normalize(cross(t.p[1] - t.p[0], t.p[2] - t.p[0]));
        image = p - 2.0 * dot(p - t.p[0], n) * n;
        shade_from = eye - 2.0 * dot(eye - t.p[0], n) * n;
        // A facet turned away from the eye shows nothing.
        front = dot(eye - t.p[0], n) > 0.0 ? dot(p - t.p[0], n) : -1.0;
        for (uint i = 0u; i < 3u; i++) {
            vec3 a = t.p[i], b = t.p[(i + 1u) % 3u], c = t.p[(i + 2u) % 3u];
            vec3 m = cross(a - eye, b - eye);
            m = dot(m, c - eye) < 0.0 ? -m : m;
            edges[i] = dot(m, image - eye);
        }
    } else {
        bool brute = view.program.x == 3u;
        Candidate c = brute ? brute_force(eye, p) : explosion(eye, p);
        if (c.found) {
            image = c.image;
            shade_from = c.point;
            front = dot(p - c.point, c.normal);
        }
        // A vertex no triangle reflects is cut away (half way along its
        // edges to vertices that are reflected). The map's triangle may be
        // a neighbour of the right one: extrapolating into it is allowed.
        edges.x = validity(c, eye, brute ? INSIDE_MARGIN : EXPLOSION_MARGIN);
    }
    gl_Position = view.clip_from_world * vec4(image, 1.0);
    out_eye = (view.pre_inverse * vec4(shade_from, 1.0)).xyz;
    gl_ClipDistance[0] = dot(vec4(in_position, 1.0), view.clip_plane);
    gl_ClipDistance[1] = front;
    gl_ClipDistance[2] = edges.x;
    gl_ClipDistance[3] = edges.y;
    gl_ClipDistance[4] = edges.z;
}
