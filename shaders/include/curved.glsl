// Reflection in a curved reflector: the GPU copy of src/optics/curved.rs and
// src/optics/explosion.rs (the tests run those against an exact solver).
// A curved view (program 2, 3, 4) reads:
//   params0: xyz the eye the reflection is seen from, w: near map radius
//   params1: xyz the reflector's centre, w: far map radius
//   curved:  x first triangle, y triangle count, z first word of this view's
//            two explosion maps, w their side in texels

// Texel buffers, not storage buffers: llvmpipe (Mesa 22) loads a storage
// buffer at a per-lane index one lane and one component at a time, each
// behind a branch; a texel fetch gathers every lane's texel at once
// (docs/performance.md, change 23).

// Every curved reflector's triangles, world space: 6 texels each (3 corners, 3 unit normals).
layout(set = 0, binding = 3) uniform samplerBuffer tri_data;

// The frame's explosion maps: per curved view, near then far, row-major,
// triangle index + 1 (0: none).
layout(set = 1, binding = 1) uniform usamplerBuffer map_texels;

const float INSIDE_MARGIN = 1e-3;
const float EXPLOSION_MARGIN = 0.25;
const float ALIGNED = 0.99;
const uint MAP_LOOKUPS = 3u;
const uint BEAM_REFINEMENTS = 2u;

struct Tri {
    vec3 p[3];
    vec3 n[3];
};

Tri load_tri(uint t) {
    int b = int(t * 6u);
    Tri tri;
    for (int i = 0; i < 3; i++) {
        tri.p[i] = texelFetch(tri_data, b + i).xyz;
        tri.n[i] = texelFetch(tri_data, b + 3 + i).xyz;
    }
    return tri;
}

vec3 safe_normalize(vec3 v) {
    float l = length(v);
    return l > 0.0 ? v / l : vec3(0.0);
}

// The eye ray after the vertex: mirrored where it faces the eye, straight on
// past the silhouette (the limit of grazing reflection).
vec3 reflected_direction(vec3 eye, vec3 v, vec3 n) {
    vec3 d = safe_normalize(v - eye);
    return dot(d, n) > 0.0 ? d : reflect(d, n);
}

bool barycentric(vec3 q0, vec3 q1, vec3 q2, vec3 p, out vec3 b) {
    vec3 e1 = q1 - q0, e2 = q2 - q0;
    vec3 nn = cross(e1, e2);
    float d = dot(nn, nn);
    if (d < 1e-20) {
        b = vec3(0.0);
        return false;
    }
    vec3 w = p - q0;
    float b1 = dot(cross(w, e2), nn) / d;
    float b2 = dot(cross(e1, w), nn) / d;
    b = vec3(1.0 - b1 - b2, b1, b2);
    return true;
}

struct Candidate {
    bool found;
    vec3 bary;
    vec3 point;
    vec3 normal;
    vec3 image;
    float path;
    float alignment;  // cos between the reflected eye ray at point and the direction to P
};

Candidate no_candidate() {
    Candidate c;
    c.found = false;
    c.bary = vec3(-1e9);
    c.point = vec3(0.0);
    c.normal = vec3(0.0, 1.0, 0.0);
    c.image = vec3(0.0);
    c.path = 1e30;
    c.alignment = -1.0;
    return c;
}

// Within `margin` of its triangle, facing the eye, and its reflected eye
// ray really heading for P: a reflection point (good() also wants P in front).
bool reflects(Candidate c, vec3 eye, float margin) {
    return c.found && min(c.bary.x, min(c.bary.y, c.bary.z)) >= -margin
        && dot(eye - c.point, c.normal) > 0.0 && c.alignment > ALIGNED;
}

bool good(Candidate c, vec3 eye, vec3 p) {
    return reflects(c, eye, INSIDE_MARGIN) && dot(p - c.point, c.normal) > 0.0;
}

// How nearly `c` is a reflection point: >= 0 where reflects() holds, and
// falling off continuously past each of its limits, so that a clip distance
// made of it cuts a triangle close to where its vertices stop being reflected.
float validity(Candidate c, vec3 eye, float margin) {
    if (!c.found) {
        return -2.0;
    }
    float v = min(c.alignment - ALIGNED, min(c.bary.x, min(c.bary.y, c.bary.z)) + margin);
    return min(v, dot(safe_normalize(eye - c.point), c.normal));
}

// The reflected-ray beam of one triangle, cut where P lies (solve_triangle).
Candidate solve_triangle(Tri t, vec3 eye, vec3 p) {
    vec3 r[3];
    vec3 q[3];
    for (uint i = 0u; i < 3u; i++) {
        r[i] = reflected_direction(eye, t.p[i], t.n[i]);
        q[i] = t.p[i] + r[i] * max(dot(p - t.p[i], r[i]), 0.0);
    }
    vec3 b;
    if (!barycentric(q[0], q[1], q[2], p, b)) {
        return no_candidate();
    }
    for (uint k = 0u; k < BEAM_REFINEMENTS; k++) {
        vec3 x = t.p[0] * b.x + t.p[1] * b.y + t.p[2] * b.z;
        float s = length(p - x);
        if (!barycentric(t.p[0] + r[0] * s, t.p[1] + r[1] * s, t.p[2] + r[2] * s, p, b)) {
            return no_candidate();
        }
    }
    Candidate c;
    c.found = true;
    c.bary = b;
    c.point = t.p[0] * b.x + t.p[1] * b.y + t.p[2] * b.z;
    c.normal = safe_normalize(t.n[0] * b.x + t.n[1] * b.y + t.n[2] * b.z);
    c.image = p - 2.0 * dot(p - c.point, c.normal) * c.normal;
    c.path = length(eye - c.point) + length(p - c.point);
    c.alignment = dot(reflect(safe_normalize(c.point - eye), c.normal), safe_normalize(p - c.point));
    return c;
}

// Keeps the better of two candidates (choose() in optics/curved.rs): on its
// triangle and in front, shortest path; else the least outside.
Candidate better(Candidate a, Candidate b, vec3 eye, vec3 p) {
    bool ga = good(a, eye, p), gb = good(b, eye, p);
    if (ga != gb) {
        return ga ? a : b;
    }
    if (ga) {
        return b.path < a.path ? b : a;
    }
    return validity(b, eye, INSIDE_MARGIN) > validity(a, eye, INSIDE_MARGIN) ? b : a;
}

// The map's frame: columns x, y, z with z from the centre towards the eye.
mat3 map_frame(vec3 centre, vec3 eye) {
    vec3 z = eye - centre;
    z = length(z) > 0.0 ? normalize(z) : vec3(0.0, 0.0, 1.0);
    vec3 hint = abs(z.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 x = normalize(cross(hint, z));
    return mat3(x, cross(z, x), z);
}

// s = (1 + x / sqrt(2(z + 1))) / 2, t likewise, in [0, 1]; the pole z = -1 is the rim.
vec2 map_coords(vec3 u) {
    float k = sqrt(max(2.0 * (u.z + 1.0), 1e-12));
    return 0.5 * (1.0 + u.xy / k);
}

vec3 sphere_exit(vec3 origin, vec3 dir, vec3 centre, float radius) {
    vec3 o = origin - centre;
    float b = dot(o, dir);
    float c = dot(o, o) - radius * radius;
    return origin + dir * (-b + sqrt(max(b * b - c, 0.0)));
}
