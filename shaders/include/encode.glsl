// The last pass of every frame: the linear HDR image to 8-bit sRGB, rounded
// exactly as the reference ray tracer rounds (linear_to_srgb in
// src/reference/color.rs), so the result does not depend on how a driver
// approximates sRGB conversion (lavapipe's sRGB formats are off by one step
// for about half of all values) or `pow`.
// The including shader defines HDR_FORMAT, the HDR target's format qualifier:
// the target is read as a storage image, which llvmpipe loads faster than it
// fetches a texel (docs/performance.md).

layout(set = 0, binding = 0, HDR_FORMAT) uniform readonly image2D hdr;

// The encode table (src/render/srgb.rs): for each bucket of floats in
// [2^-13, 1) (an exponent and the top 8 bits of the mantissa), the code of
// its first value (bits 16 and up) and where in the bucket the code goes up
// by one (the low 15 bits of the first such value; 1 << 15 where it does
// not). A texel fetch gathers every lane's entry at once, where `pow` was a
// third of the pass on llvmpipe.
layout(set = 0, binding = 1) uniform usamplerBuffer steps;

const uint LOWEST = 0x39000000u;  // 2^-13: everything below encodes to 0
const uint ONE = 0x3f800000u;
const uint INFINITY = 0x7f800000u;

layout(location = 0) out vec4 out_color;

float encode(float c) {
    uint b = floatBitsToUint(c);
    uint s = texelFetch(steps, int((clamp(b, LOWEST, ONE - 1u) - LOWEST) >> 15u)).x;
    uint k = (s >> 16u) + uint((b & 0x7fffu) >= (s & 0xffffu));
    // Below 2^-13, negative (the sign bit) or NaN: 0; from 1 to +infinity: 255.
    k = (b < LOWEST || b > INFINITY) ? 0u : (b >= ONE ? 255u : k);
    // Exactly k / 255, so the UNORM store cannot round it another way.
    return float(k) / 255.0;
}

void main() {
    vec3 c = imageLoad(hdr, ivec2(gl_FragCoord.xy)).rgb;
    out_color = vec4(encode(c.r), encode(c.g), encode(c.b), 1.0);
}
