#version 460
// gpu_targets test: writes the triangle's ID into an R32_UINT target.

layout(location = 0) flat in uint id;
layout(location = 0) out uint out_id;

void main() {
    out_id = id;
}
