#version 460
#extension GL_GOOGLE_include_directive : require
// The planar refractor's surface (refraction/surface.frag): the scene's
// vertex program, passing the whole material.
#define SURFACE_OWN
#include "scene_vertex.glsl"
