// gltf_loader.h: glTF 2.0 (.gltf, .glb) -> clr::Scene, validated on the host.
#pragma once

#include <string>
#include <vector>

#include "scene/scene.h"

namespace clr {

// Loads the default scene of a glTF file. Throws clr::Error("<path>: <problem>") for anything
// that cannot be rendered; recoverable problems (skipped primitive modes, unsupported extensions,
// dropped non-finite triangles) become Scene::warnings.
Scene load_gltf(const std::string& path);

// The same from bytes already in memory (the fuzzer's entry point): `name` stands for the file in
// messages and decides .gltf/.glb by extension and magic; relative URIs resolve in base_dir.
Scene load_gltf_from_memory(const std::vector<unsigned char>& bytes, const std::string& name,
                            const std::string& base_dir);

}  // namespace clr
