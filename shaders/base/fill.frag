#version 460
// A flat colour (with the full-screen triangle: "clear where the stencil says").

layout(push_constant) uniform Fill {
    vec4 color;
} fill;

layout(location = 0) out vec4 out_color;

void main() {
    out_color = fill.color;
}
