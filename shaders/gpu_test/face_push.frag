#version 460
// gpu_targets test: the colour of face `face` (as face_view.frag makes it),
// for the one-pass-per-face fallback.

layout(push_constant) uniform Push {
    uint face;
} push;

layout(location = 0) out vec4 color;

void main() {
    uint f = push.face;
    color = vec4(float(40u * f + 15u), float(250u - 35u * f), float(17u * f + 3u), 255.0) / 255.0;
}
