// api_internal.h: what the public API's implementation files share: the pimpl structs behind
// include/clraster/*.h and the translation of internal errors into clraster::Error.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "clraster/clraster.h"
#include "common/error.h"
#include "pipeline/opencl_device.h"
#include "scene/scene.h"
#include "settings/render_settings.h"

namespace clraster {

struct Scene::Impl {
    std::string synthetic_spec;                   // non-empty: built per viewport size
    std::shared_ptr<const clr::Scene> described;  // as made (what source(), warnings() ... read)
    // What renders read: the scene, or a synthetic scene at the last size built, with an id
    // unique per scene built (renderers keep what they uploaded by it).
    mutable std::mutex mutex;
    mutable std::shared_ptr<const clr::Scene> scene;
    mutable uint64_t id = 0;
    mutable int built_width = 0, built_height = 0;

    // The scene to render at width x height (a synthetic scene is rebuilt when the size changed).
    std::shared_ptr<const clr::Scene> at_size(int width, int height, uint64_t* id_out) const;
};

struct Settings::Impl {
    clr::RenderSettings settings;
    std::map<std::string, std::string> given;  // name -> text, as set()
};

namespace api_detail {

uint64_t next_scene_id();

Device public_device(const clr::DeviceInfo& info);

// The settings after the checks that involve several options, with the CLI's messages.
clr::RenderSettings checked_settings(const Settings& settings);

// Runs `body`, turning internal errors into clraster::Error with the CLI's message.
template <typename F>
auto translate_errors(F&& body) -> decltype(body()) {
    try {
        return body();
    } catch (const clraster::Error&) {
        throw;
    } catch (const clr::Error& e) {
        throw clraster::Error(e.what());
    } catch (const cl::Error& e) {
        throw clraster::Error(std::string(e.what()) + ": " + clr::cl_error_name(e.err()));
    } catch (const std::bad_alloc&) {
        throw clraster::Error("out of host memory");
    }
}

}  // namespace api_detail
}  // namespace clraster
