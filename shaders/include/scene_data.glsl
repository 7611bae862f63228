// Resources shared by every pass that draws the scene. Layouts match
// `src/render/scene_data.rs` (std430) and `src/render/push.rs`.

#define MAX_TEXTURES 16

struct Light {
    vec4 position;   // xyz: position (point) or travel direction (directional); w: 1 point, 0 directional
    vec4 radiance;   // rgb: color * intensity
};

struct Material {
    vec4 diffuse;    // rgb, a: texture index or -1
    vec4 specular;   // rgb, a: shininess
    vec4 emissive;   // rgb
    vec4 reflectance; // rgb
};

layout(std430, set = 0, binding = 0) readonly buffer Frame {
    vec4 ambient;        // rgb
    uvec4 counts;        // x: light count
    Light lights[];
} frame;

layout(std430, set = 0, binding = 1) readonly buffer Materials {
    Material materials[];
};

layout(set = 0, binding = 2) uniform sampler2D textures[MAX_TEXTURES];

layout(push_constant) uniform Push {
    mat4 clip_from_world;  // projection * view (* reflection, for virtual scenes)
    vec4 clip_plane;       // world-space plane; geometry with dot(p, 1) < 0 is clipped
    vec4 eye;              // xyz: eye position the shading sees
    uvec4 ids;             // x: material index
} pc;
