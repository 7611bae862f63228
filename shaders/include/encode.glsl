// The last pass of every frame: the linear HDR image to 8-bit sRGB with the
// exact transfer function and round-to-nearest, so the result does not depend
// on how a driver approximates sRGB conversion (lavapipe's is off by one step
// for about half of all values). The reference ray tracer encodes the same way.
// The including shader defines HDR_FORMAT, the HDR target's format qualifier:
// the target is read as a storage image, which llvmpipe loads faster than it
// fetches a texel (docs/performance.md).

layout(set = 0, binding = 0, HDR_FORMAT) uniform readonly image2D hdr;

layout(location = 0) out vec4 out_color;

float encode(float c) {
    c = clamp(c, 0.0, 1.0);
    float s = c <= 0.0031308 ? c * 12.92 : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
    // Exactly k / 255, so the UNORM store cannot round it another way.
    return floor(s * 255.0 + 0.5) / 255.0;
}

void main() {
    vec3 c = imageLoad(hdr, ivec2(gl_FragCoord.xy)).rgb;
    out_color = vec4(encode(c.r), encode(c.g), encode(c.b), 1.0);
}
