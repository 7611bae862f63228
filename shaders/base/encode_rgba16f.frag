#version 460
#extension GL_GOOGLE_include_directive : require
// The encode pass for an RGBA16F HDR target (MIRAGE_HDR_FORMAT=rgba16f, to
// measure what the format costs).
#define HDR_FORMAT rgba16f
#include "encode.glsl"
