// The placement of the smooth curved programs (`interpolated`, `explosion`):
// where the eye sees a scene vertex in the view's curved reflector. Run once
// per vertex and view by the placement pass (curved/place.comp), whose
// results the curved vertex program (curved/virtual.vert) reads.
// Needs scene_data.glsl and curved.glsl first.

// The placed vertices of the frame, two vec4 per vertex and view: xyz where
// the vertex is seen, w its front clip distance; xyz the point it is shaded
// from, w its validity clip distance. A view's first is views[0].program.z times
// the subdivided vertex count (frame.counts.y).
// Written only by the placement pass (vertex stages may not write storage).
// The vertex program reads them as texels (curved.glsl says why).
#ifdef PLACEMENT_PASS
layout(std430, set = 1, binding = 2) writeonly buffer PlacedVertices {
    vec4 placed[];
};
#else
layout(set = 1, binding = 3) uniform samplerBuffer placed;
#endif

uint placed_index(uint vertex) {
    return 2u * (views[0].program.z * frame.counts.y + vertex);
}

// `interpolated`: every triangle tried.
Candidate brute_force(vec3 eye, vec3 p) {
    Candidate best = no_candidate();
    for (uint i = 0u; i < view.curved.y; i++) {
        best = better(best, solve_triangle(load_tri(views[0].curved.x + i), eye, p), eye, p);
    }
    return best;
}

uint map_texel(uint which, vec2 st) {
    uint size = views[0].curved.w;
    uvec2 xy = uvec2(clamp(floor(st * float(size)), vec2(0.0), vec2(float(size - 1u))));
    return texelFetch(map_texels, int(views[0].curved.z + which * size * size + xy.y * size + xy.x)).x;
}

// Looks map `m` up (lookup() in optics/explosion.rs): first in P's direction
// from the centre, then where the ray from the reflection point found to P
// meets the map's sphere, which is what the map is indexed by.
Candidate map_lookup(uint m, vec3 eye, vec3 p) {
    vec3 centre = views[0].params1.xyz;
    float radius = m == 0u ? views[0].params0.w : views[0].params1.w;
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
        Candidate next = solve_triangle(load_tri(views[0].curved.x + id - 1u), eye, p);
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
    vec3 centre = views[0].params1.xyz;
    Candidate c[2];
    c[0] = map_lookup(0u, eye, p);
    c[1] = map_lookup(1u, eye, p);
    if (!c[0].found || !c[1].found || good(c[0], eye, p) != good(c[1], eye, p)) {
        return better(c[0], c[1], eye, p);
    }
    float w = clamp((length(p - centre) - views[0].params0.w)
                    / max(views[0].params1.w - views[0].params0.w, 1e-6), 0.0, 1.0);
    Candidate b = c[0];
    b.image = mix(c[0].image, c[1].image, w);
    b.point = mix(c[0].point, c[1].point, w);
    b.normal = safe_normalize(mix(c[0].normal, c[1].normal, w));
    return b;
}

struct Placement {
    vec3 image;       // where the vertex is seen
    vec3 shade_from;  // where it is shaded from (its reflection point)
    float front;      // > 0: in front of the reflection plane
    float validity;   // >= 0: it has a reflection point
};

Placement place_smooth(vec3 position, bool brute) {
    vec3 p = (views[0].pre * vec4(position, 1.0)).xyz;
    vec3 eye = views[0].params0.xyz;
    Placement r;
    r.image = p;
    r.shade_from = eye;
    r.front = -1.0;
    Candidate c = brute ? brute_force(eye, p) : explosion(eye, p);
    if (c.found) {
        r.image = c.image;
        r.shade_from = c.point;
        r.front = dot(p - c.point, c.normal);
    }
    // A vertex no triangle reflects is cut away (half way along its
    // edges to vertices that are reflected). The map's triangle may be
    // a neighbour of the right one: extrapolating into it is allowed.
    r.validity = validity(c, eye, brute ? INSIDE_MARGIN : EXPLOSION_MARGIN);
    return r;
}
