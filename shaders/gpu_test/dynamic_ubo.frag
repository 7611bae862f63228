#version 460
// gpu_targets test: the colour of a uniform buffer read at a dynamic offset.

layout(set = 0, binding = 0) uniform View {
    vec4 color;
} view;

layout(location = 0) out vec4 color;

void main() {
    color = view.color;
}
