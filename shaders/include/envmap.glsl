// Cube-map lookups. The six faces (+X, -X, +Y, -Y, +Z, -Z) lie side by side
// in one 2D image, face i at column i % 3, row i / 3; the face and its (s, t)
// are chosen here exactly as Vulkan's cube-map face selection does
// (optics::cube_lookup is the same table on the CPU), and filtering stays
// inside the face (its outermost half texel is clamped). Each
// texel's alpha is its distance from the cube's centre (base/scene.frag with
// view.program.y = 1), so a ray that starts off-centre can find where it meets
// the surroundings instead of assuming they are infinitely far.

vec4 env_at(sampler2D env, vec3 d) {
    vec3 a = abs(d);
    float layer;
    float ma;
    vec2 st;
    if (a.x >= a.y && a.x >= a.z) {
        ma = a.x;
        layer = d.x > 0.0 ? 0.0 : 1.0;
        st = d.x > 0.0 ? vec2(-d.z, -d.y) : vec2(d.z, -d.y);
    } else if (a.y >= a.z) {
        ma = a.y;
        layer = d.y > 0.0 ? 2.0 : 3.0;
        st = d.y > 0.0 ? vec2(d.x, d.z) : vec2(d.x, -d.z);
    } else {
        ma = a.z;
        layer = d.z > 0.0 ? 4.0 : 5.0;
        st = d.z > 0.0 ? vec2(d.x, -d.y) : vec2(-d.x, -d.y);
    }
    float size = float(textureSize(env, 0).y) * 0.5;
    vec2 inside = clamp(0.5 * (st / ma + 1.0), vec2(0.5 / size), vec2(1.0 - 0.5 / size));
    vec2 cell = vec2(mod(layer, 3.0), floor(layer / 3.0));
    return textureLod(env, (cell + inside) / vec2(3.0, 2.0), 0.0);
}

// Colour seen along the ray x0 + t * d (x0 relative to the cube's centre, d
// unit): fixed-point iterations on |x0 + t d| = the distance stored towards
// the current guess (a "distance impostor").
// The last lookup is the ninth round of the loop, and the loop is not
// unrolled: one lookup in the program instead of nine, which llvmpipe
// compiles and runs faster (docs/performance.md, change 34).
vec3 env_along(sampler2D env, vec3 x0, vec3 d) {
    vec3 towards = d;
    float b = dot(x0, d);
    float c = dot(x0, x0);
    vec4 seen;
    [[dont_unroll]] for (int i = 0; i <= 8; ++i) {
        seen = env_at(env, towards);
        if (i == 8) {
            break;
        }
        float r = seen.a;
        // Where r is nearer than the ray ever gets, keep the last guess.
        float disc = max(b * b - (c - r * r), 0.0);
        towards = x0 + (sqrt(disc) - b) * d;
    }
    return seen.rgb;
}
