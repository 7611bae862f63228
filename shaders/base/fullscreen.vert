#version 460
// One triangle that covers the whole viewport, at the far plane (depth 1),
// so passes that write depth with it reset depth to "nothing here".

void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 1.0, 1.0);
}
