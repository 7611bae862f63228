// The local shading equation of docs/scene-format.md, in linear RGB.
// The reference ray tracer (src/reference) implements the same formula.

// The terms the draw's material has (src/render/shading.rs): llvmpipe runs
// both sides of a branch, so without these every fragment of every material
// paid for the texture lookup and the specular highlight.
layout(constant_id = 1) const bool TEXTURED = true;
layout(constant_id = 2) const bool SPECULAR = true;

vec3 diffuse_color(Material m, vec2 uv) {
    vec3 kd = m.diffuse.rgb;
    int tex = int(m.diffuse.a);
    if (TEXTURED && tex >= 0) {
        // v = 0 is the bottom row of the image (the OBJ convention).
        kd *= texture(textures[tex], vec2(uv.x, 1.0 - uv.y)).rgb;
    }
    return kd;
}

// The scene's light count, fixed when its pipelines are made. A loop with a
// constant trip count is unrolled, and llvmpipe then loads each light once
// for all pixels instead of pixel by pixel at a loop index: with the count
// read from the Frame buffer, the light loop was half the shading time of a
// frame on lavapipe (docs/performance.md).
layout(constant_id = 0) const uint LIGHT_COUNT = 0u;

// The lights in a uniform buffer, read at indices the unrolled loop makes
// constant: llvmpipe then loads each word once for all pixels, where from
// the Frame storage buffer it loaded them lane by lane (docs/performance.md).
// Nothing here decides a branch per draw, so lavapipe's uniform inlining
// (scene_data.glsl) compiles at most one variant, for the scene's lights.
layout(std140, set = 0, binding = 5) uniform Lights {
    vec4 ambient;                  // rgb
    Light lights[LIGHT_COUNT + 1u]; // the last one unused
} lighting;

vec3 local_color(Material m, vec3 p, vec3 n, vec2 uv, vec3 eye) {
    vec3 kd = diffuse_color(m, uv);
    vec3 c = m.emissive.rgb + lighting.ambient.rgb * kd;
    vec3 N = normalize(n);
    vec3 V = normalize(eye - p);
    for (uint i = 0u; i < LIGHT_COUNT; ++i) {
        Light l = lighting.lights[i];
        vec3 L = l.position.w > 0.5 ? normalize(l.position.xyz - p) : normalize(-l.position.xyz);
        float ndl = dot(N, L);
        if (ndl > 0.0) {
            if (SPECULAR) {
                vec3 H = normalize(L + V);
                // pow(0, 0) is undefined in GLSL; the scene format means x^0 = 1.
                float spec = m.specular.a > 0.0 ? pow(max(dot(N, H), 0.0), m.specular.a) : 1.0;
                c += l.radiance.rgb * (kd * ndl + m.specular.rgb * spec);
            } else {
                // specular is black: the term above adds exactly zero.
                c += l.radiance.rgb * (kd * ndl);
            }
        }
    }
    return c;
}
