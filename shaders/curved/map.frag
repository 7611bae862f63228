#version 460

// An explosion map texel: the index + 1 of the reflector triangle (an
// integer target, so no rounding).

layout(location = 0) flat in uint in_id;
layout(location = 0) out uint out_id;

void main() {
    out_id = in_id;
}
