#version 460
#extension GL_GOOGLE_include_directive : require
// The encode pass for the RGBA32F HDR target (the default).
#define HDR_FORMAT rgba32f
#include "encode.glsl"
