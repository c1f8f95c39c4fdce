// specialization.h: the OpenCL build options that specialise the kernels for one scene and one
// set of render settings, so a scene compiles in only what it needs (no texture code without
// textures, no light loop for one light, no per-vertex lighting for Phong). Only the shading program
// is specialised (program_groups.h); programs are cached by their options (program_cache.cpp).
#pragma once

#include <string>

#include "scene/scene.h"
#include "settings/render_settings.h"

namespace clr {

// What the scene, as rendered with these settings, uses.
struct SceneFeatures {
    bool textures = false;       // some material slot samples a texture
    bool vertex_colors = false;  // COLOR_0, with scene lighting
    bool emissive = false;       // an emissive factor, with scene lighting
    bool unlit = false;          // KHR_materials_unlit, with scene lighting
    bool blend = false;          // alpha BLEND, with scene lighting
    bool normal_maps = false;    // a normal map with UVs and tangents, with scene lighting
    bool skinning = false;       // a draw is skinned (joint matrices and a mesh with JOINTS_0)
    bool morphing = false;       // a draw's mesh has morph targets
    uint32_t light_count = 1;
    bool directional_lights_only = true;
};

// Every feature compiled in, FrameParams deciding at run time: the same for every scene.
std::string general_program_options();

// The build options: "-DCLR_GENERAL ..." (every feature compiled in, FrameParams decides at run
// time) when settings.general_kernels, else the specialisation for `features`.
std::string program_options(const SceneFeatures& features, const RenderSettings& settings);

// What the vertex program adds to the general options for the scene: " -DCLR_SKINNING" and
// " -DCLR_MORPHING" where it has skins or morph targets, so other scenes run the plain transform.
std::string vertex_program_options(const SceneFeatures& features);

}  // namespace clr
