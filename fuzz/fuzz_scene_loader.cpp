// libFuzzer target over the scene loader and the renderer's host-side validation: any input must
// either load into a scene that validate_scene accepts or throw clr::Error with a one-line message
// starting with the file's name — never crash, hang or read out of bounds (AddressSanitizer).
#include "common/error.h"
#include "scene/gltf_loader.h"
#include "pipeline/renderer.h"

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

// Relative buffer and image URIs of the seed corpus resolve here (scripts/fuzz prepares it).
static std::string resource_dir() {
    const char* dir = std::getenv("CLRASTER_FUZZ_RESOURCES");
    return dir ? dir : ".";
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::vector<unsigned char> bytes(data, data + size);
    // The name only matters for its extension: GLB when the bytes start with its magic.
    const char* name = size >= 4 && std::memcmp(data, "glTF", 4) == 0 ? "fuzz.glb" : "fuzz.gltf";
    try {
        clr::Scene scene = clr::load_gltf_from_memory(bytes, name, resource_dir());
        clr::validate_scene(scene);
    } catch (const clr::Error& e) {
        std::string message = e.what();
        if (message.find('\n') != std::string::npos || message.rfind(name, 0) != 0) std::abort();
    }
    return 0;
}
