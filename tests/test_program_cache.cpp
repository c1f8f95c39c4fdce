// The program cache: where it is, what it holds, clearing it, keys that change with every input
// of a build, a damaged entry rebuilt, and the policy that renders a scene with the cached general
// program instead of waiting for its specialisation to compile (the same image).
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "pipeline/program_cache.h"
#include "pipeline/renderer.h"
#include "pipeline/specialization.h"
#include "scene/camera.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

namespace fs = std::filesystem;
using test_support::TempDir;

namespace {

// Points the program cache at a fresh folder for the test's scope.
struct ScopedCacheDir {
    TempDir dir;
    std::string previous;
    bool had_previous = false;
    ScopedCacheDir() {
        if (const char* p = std::getenv("CLRASTER_CACHE_DIR")) {
            previous = p;
            had_previous = true;
        }
        setenv("CLRASTER_CACHE_DIR", dir.path.c_str(), 1);
    }
    ~ScopedCacheDir() {
        if (had_previous)
            setenv("CLRASTER_CACHE_DIR", previous.c_str(), 1);
        else
            unsetenv("CLRASTER_CACHE_DIR");
    }
};

struct LoadResult {
    bool general = false, from_cache = false;
    std::vector<uint8_t> rgba8;
};

LoadResult load_and_render(const clr::Scene& scene, clr::RenderSettings settings, clr::ProgramPolicy policy) {
    settings.width = 48;
    settings.height = 32;
    clr::Renderer renderer(test_support::test_device());
    renderer.set_program_policy(policy);
    renderer.load(scene, settings);
    renderer.render(clr::make_view(scene, clr::kAutoCamera, settings.width, settings.height));
    return {renderer.general_program(), renderer.program_from_cache(), renderer.read_rgba8()};
}

}  // namespace

TEST_CASE("program cache: builds fill it, info counts them, clear empties it", "[cache]") {
    ScopedCacheDir cache;
    CHECK(clr::program_cache_directory() == cache.dir.path);
    CHECK(clr::program_cache_info().entries == 0);
    const clr::Scene scene = clr::make_synthetic_scene("sphere:200", 48, 32);
    clr::RenderSettings settings;
    LoadResult first = load_and_render(scene, settings, clr::ProgramPolicy::Specialised);
    CHECK_FALSE(first.from_cache);
    const clr::ProgramCacheInfo info = clr::program_cache_info();
    CHECK(info.entries == 1);
    CHECK(info.bytes > 1000);
    LoadResult second = load_and_render(scene, settings, clr::ProgramPolicy::Specialised);
    CHECK(second.from_cache);
    CHECK(second.rgba8 == first.rgba8);
    settings.shading = clr::ShadingMode::Flat;  // another specialisation: another entry
    CHECK_FALSE(load_and_render(scene, settings, clr::ProgramPolicy::Specialised).from_cache);
    CHECK(clr::program_cache_info().entries == 2);
    const clr::ProgramCacheInfo removed = clr::clear_program_cache();
    CHECK(removed.entries == 2);
    CHECK(clr::program_cache_info().entries == 0);
    CHECK_FALSE(load_and_render(scene, settings, clr::ProgramPolicy::Specialised).from_cache);
}

TEST_CASE("program cache: the key changes with the source, the options and the driver", "[cache]") {
    const clr::DeviceInfo device = test_support::test_device();
    const std::string key = clr::program_cache_key("kernel void f() {}", device, "-DA");
    CHECK(key.size() == 16);
    CHECK(clr::program_cache_key("kernel void f() {}", device, "-DA") == key);
    CHECK(clr::program_cache_key("kernel void f() { }", device, "-DA") != key);
    CHECK(clr::program_cache_key("kernel void f() {}", device, "-DB") != key);
    clr::DeviceInfo other_driver = device;
    other_driver.driver_version += "-next";
    CHECK(clr::program_cache_key("kernel void f() {}", other_driver, "-DA") != key);
}

TEST_CASE("program cache: a damaged entry is rebuilt, not used", "[cache]") {
    ScopedCacheDir cache;
    const clr::Scene scene = clr::make_synthetic_scene("sphere:200", 48, 32);
    const LoadResult built = load_and_render(scene, {}, clr::ProgramPolicy::Specialised);
    REQUIRE(clr::program_cache_info().entries == 1);
    for (const auto& entry : fs::directory_iterator(cache.dir.path))
        std::ofstream(entry.path()) << "not a program";
    const LoadResult rebuilt = load_and_render(scene, {}, clr::ProgramPolicy::Specialised);
    CHECK_FALSE(rebuilt.from_cache);
    CHECK(rebuilt.rgba8 == built.rgba8);
    CHECK(load_and_render(scene, {}, clr::ProgramPolicy::Specialised).from_cache);  // written again
}

TEST_CASE("program policy: an uncached specialisation renders with the cached general program, same image",
          "[cache]") {
    ScopedCacheDir cache;
    const clr::Scene scene = clr::make_synthetic_scene("quads:3:tex", 48, 32);
    clr::RenderSettings general;
    general.general_kernels = true;
    // Nothing cached: the specialisation is compiled even when the policy prefers cached programs.
    const LoadResult compiled = load_and_render(scene, {}, clr::ProgramPolicy::PreferCached);
    CHECK_FALSE(compiled.general);
    clr::clear_program_cache();
    // Only the general program cached: PreferCached takes it, Specialised compiles.
    REQUIRE(load_and_render(scene, general, clr::ProgramPolicy::Specialised).general);
    const LoadResult fallback = load_and_render(scene, {}, clr::ProgramPolicy::PreferCached);
    CHECK(fallback.general);
    CHECK(fallback.from_cache);
    CHECK(fallback.rgba8 == compiled.rgba8);
    const LoadResult specialised = load_and_render(scene, {}, clr::ProgramPolicy::Specialised);
    CHECK_FALSE(specialised.general);
    CHECK_FALSE(specialised.from_cache);
    CHECK(specialised.rgba8 == compiled.rgba8);
    // Now the specialisation is cached too: PreferCached takes it.
    const LoadResult cached = load_and_render(scene, {}, clr::ProgramPolicy::PreferCached);
    CHECK_FALSE(cached.general);
    CHECK(cached.from_cache);
}
