// synthetic_scenes.h: the benchmark scenes of CONVENTIONS.md ("Synthetic scenes").
#pragma once

#include <string>

#include "scene/scene.h"

namespace clr {

// spec: "sphere:N", "sphere:N:tex", "wireframe:N" (the sphere and its edges as segments),
// "quads:L", "quads:L:tex", "skinned:N" (a skinned, morphed tube of at least N triangles: the
// skinning benchmark, not in CONVENTIONS.md). quads depend on the viewport's aspect ratio, hence
// width and height. Throws clr::Error for a malformed spec.
Scene make_synthetic_scene(const std::string& spec, int width, int height);

// The 512 x 256 checker texture of the ":tex" variants.
Texture make_checker_texture();

}  // namespace clr
