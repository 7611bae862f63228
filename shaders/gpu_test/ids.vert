#version 460
// gpu_targets test: three triangles given in pixels of a 16×16 target, each
// carrying its own ID (flat: no interpolation, no float rounding). The ID
// comes from the vertex index rather than gl_PrimitiveID, which fragment
// shaders may only read with the geometry-shader feature.

const vec2 PIXELS[9] = vec2[](
    vec2(1, 1), vec2(9, 1), vec2(1, 7),
    vec2(15, 2), vec2(15, 14), vec2(10, 14),
    vec2(2, 15), vec2(8, 9), vec2(8, 15)
);

layout(location = 0) flat out uint id;

void main() {
    gl_Position = vec4(PIXELS[gl_VertexIndex] / 8.0 - 1.0, 0.0, 1.0);
    // High bits set: a detour through float would lose the low ones.
    id = 0xABC00000u + uint(gl_VertexIndex / 3) + 1u;
}
