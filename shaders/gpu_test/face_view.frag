#version 460
#extension GL_EXT_multiview : require
// gpu_targets test: every view of a multiview pass (a cube face) gets its
// own colour, exact in 8 bits; tests/gpu_targets.rs computes the same.

layout(location = 0) out vec4 color;

void main() {
    uint f = uint(gl_ViewIndex);
    color = vec4(float(40u * f + 15u), float(250u - 35u * f), float(17u * f + 3u), 255.0) / 255.0;
}
