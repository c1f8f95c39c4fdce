// The program cache: where it is, what it holds, clearing it, keys that change with every input
// of a build, a damaged entry rebuilt, and the policy that renders a scene with the cached general
// program instead of waiting for its specialisation to compile (the same image). The programs per
// group of stages: a new material feature recompiles only shading, every kernel file has a group,
// and a batch whose frames need two specialisations compiles them beside its first frames.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "batch/batch_job.h"
#include "pipeline/embedded_kernels.h"
#include "pipeline/program_cache.h"
#include "pipeline/program_groups.h"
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
    std::map<std::string, clr::ProgramSource> sources;  // by group name
};

LoadResult load_and_render(const clr::Scene& scene, clr::RenderSettings settings, clr::ProgramPolicy policy) {
    settings.width = 48;
    settings.height = 32;
    clr::Renderer renderer(test_support::test_device());
    renderer.set_program_policy(policy);
    renderer.load(scene, settings);
    renderer.render(clr::make_view(scene, clr::kAutoCamera, settings.width, settings.height));
    LoadResult result{renderer.general_program(), renderer.program_from_cache(), renderer.read_rgba8(), {}};
    for (const clr::ProgramBuild& b : renderer.program_builds())
        result.sources[clr::program_group_name(b.group)] = b.source;
    return result;
}

// Cached programs per group, from cache info.
std::map<std::string, size_t> cached_per_group() {
    std::map<std::string, size_t> count;
    for (const clr::CachedProgram& p : clr::program_cache_info().programs) ++count[p.group];
    return count;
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
    CHECK(info.entries == clr::kProgramGroupCount);  // one program per group
    CHECK(info.bytes > 1000);
    for (const clr::CachedProgram& p : info.programs) {
        CHECK(p.compile_ms > 0.0);  // the note beside each binary
        CHECK(p.options.find("-cl-std=CL1.2") != std::string::npos);
    }
    LoadResult second = load_and_render(scene, settings, clr::ProgramPolicy::Specialised);
    CHECK(second.from_cache);
    CHECK(second.rgba8 == first.rgba8);
    settings.shading = clr::ShadingMode::Flat;  // another specialisation: another shading entry
    CHECK_FALSE(load_and_render(scene, settings, clr::ProgramPolicy::Specialised).from_cache);
    CHECK(clr::program_cache_info().entries == clr::kProgramGroupCount + 1);
    const clr::ProgramCacheInfo removed = clr::clear_program_cache();
    CHECK(removed.entries == clr::kProgramGroupCount + 1);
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
    REQUIRE(clr::program_cache_info().entries == clr::kProgramGroupCount);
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

TEST_CASE("program groups: a new material or shading feature recompiles only the shading program",
          "[cache][program-groups]") {
    ScopedCacheDir cache;
    const clr::Scene plain = clr::make_synthetic_scene("sphere:200", 48, 32);
    const clr::Scene textured = clr::make_synthetic_scene("quads:3:tex", 48, 32);
    const LoadResult first = load_and_render(plain, {}, clr::ProgramPolicy::Specialised);
    for (clr::ProgramGroup g : clr::kProgramGroups)
        CHECK(first.sources.at(clr::program_group_name(g)) == clr::ProgramSource::Compiled);
    // Textures (a material feature), then Gouraud shading with specular off (shading features):
    // vertex, setup, coverage and output come from the cache, shading is compiled.
    clr::RenderSettings gouraud;
    gouraud.shading = clr::ShadingMode::Gouraud;
    gouraud.specular = false;
    const std::vector<std::pair<const clr::Scene*, clr::RenderSettings>> changes = {{&textured, {}},
                                                                                    {&plain, gouraud}};
    for (const auto& [scene, settings] : changes) {
        const LoadResult changed = load_and_render(*scene, settings, clr::ProgramPolicy::Specialised);
        for (clr::ProgramGroup g : clr::kProgramGroups) {
            INFO(clr::program_group_name(g));
            CHECK(changed.sources.at(clr::program_group_name(g)) == (g == clr::ProgramGroup::Shading
                                                                         ? clr::ProgramSource::Compiled
                                                                         : clr::ProgramSource::Cached));
        }
    }
    // What cache info lists: one entry for each group but shading, three shading specialisations.
    std::map<std::string, size_t> expected;
    for (clr::ProgramGroup g : clr::kProgramGroups)
        expected[clr::program_group_name(g)] = g == clr::ProgramGroup::Shading ? 3 : 1;
    CHECK(cached_per_group() == expected);
    // The images match the same scenes rendered with every group built from one set of options
    // (the general program throughout).
    clr::RenderSettings general;
    general.general_kernels = true;
    CHECK(load_and_render(textured, general, clr::ProgramPolicy::Specialised).rgba8 ==
          load_and_render(textured, {}, clr::ProgramPolicy::Specialised).rgba8);
}

TEST_CASE("program groups: every kernel file has a group, every group holds its own files only",
          "[cache][program-groups]") {
    std::set<std::string> in_table;
    for (const clr::KernelFileGroup& row : clr::kernel_file_groups()) in_table.insert(row.file);
    for (const clr::EmbeddedKernel& k : clr::embedded_kernel_sources()) {
        INFO(k.name);
        CHECK(in_table.count(k.name) == 1);
    }
    for (const clr::KernelFileGroup& row : clr::kernel_file_groups())
        for (clr::ProgramGroup g : clr::kProgramGroups) {
            INFO(row.file << " in the " << clr::program_group_name(g) << " program");
            const bool contains = clr::program_group_source(g).find(std::string("/* ---- ") + row.file +
                                                                    " ---- */") != std::string::npos;
            CHECK(contains == (row.shared || row.group == g));
        }
    CHECK(clr::group_of_kernel("vertex_transform") == clr::ProgramGroup::Vertex);
    CHECK(clr::group_of_kernel("setup_attributes") == clr::ProgramGroup::Setup);
    CHECK(clr::group_of_kernel("rasterize_tiles") == clr::ProgramGroup::Coverage);
    CHECK(clr::group_of_kernel("shade_spans_srgb8") == clr::ProgramGroup::Shading);
    CHECK(clr::group_of_kernel("sample_texture_points") == clr::ProgramGroup::Shading);  // a shared file's
    CHECK(clr::group_of_kernel("resolve_samples") == clr::ProgramGroup::Output);
    // Only shading is specialised: the other groups' options do not depend on the scene.
    const clr::ProgramOptions a = clr::group_options("-DCLR_LIGHT_COUNT=1"),
                              b = clr::group_options("-DCLR_UNLIT");
    for (clr::ProgramGroup g : clr::kProgramGroups)
        CHECK((a[g] == b[g]) == (g != clr::ProgramGroup::Shading));
}

TEST_CASE("program groups: a changed source or option of one group never reuses its cached program",
          "[cache][program-groups]") {
    ScopedCacheDir cache;
    const clr::DeviceInfo device = test_support::test_device();
    cl::Context context(device.device);
    // Each group's key covers its own source: the same options give a different key per group.
    std::set<std::string> keys;
    for (clr::ProgramGroup g : clr::kProgramGroups)
        keys.insert(clr::program_cache_key(clr::program_group_source(g), device, "-DA"));
    CHECK(keys.size() == clr::kProgramGroupCount);
    // A group's source changed by one character changes its key.
    const std::string& setup = clr::program_group_source(clr::ProgramGroup::Setup);
    CHECK(clr::program_cache_key(setup + " ", device, "-DA") != clr::program_cache_key(setup, device, "-DA"));
    // Options: the same build is cached, another option is compiled, per group.
    CHECK_FALSE(clr::build_program(context, device, clr::ProgramGroup::Coverage, "-DCLR_GENERAL").from_cache);
    CHECK(clr::build_program(context, device, clr::ProgramGroup::Coverage, "-DCLR_GENERAL").from_cache);
    CHECK_FALSE(clr::program_is_cached(device, clr::ProgramGroup::Output, "-DCLR_GENERAL"));
    CHECK_FALSE(
        clr::build_program(context, device, clr::ProgramGroup::Coverage, "-DCLR_GENERAL -DCLR_TEXTURES")
            .from_cache);
    CHECK(cached_per_group() == std::map<std::string, size_t>{{"coverage", 2}});
}

TEST_CASE("program groups: a batch needing two specialisations compiles them beside its first frames",
          "[cache][program-groups][batch]") {
    // PoCL's own kernel cache would let a specialisation "compile" in milliseconds when an earlier
    // run built the same source, racing the first frame; an empty one makes it take seconds.
    // (Read when PoCL starts: this holds when the test runs in a process of its own, as ctest runs it.)
    TempDir pocl_cache;
    setenv("POCL_CACHE_DIR", pocl_cache.path.c_str(), 1);
    ScopedCacheDir cache;
    TempDir dir;
    const int width = 64, height = 48;
    // Only the general program is cached: frames can start before the specialisations exist.
    clr::RenderSettings general;
    general.general_kernels = true;
    load_and_render(clr::make_synthetic_scene("sphere:8", 48, 32), general, clr::ProgramPolicy::Specialised);
    REQUIRE(cached_per_group()["shading"] == 1);
    const std::string job_text =
        "{\"defaults\": {\"width\": " + std::to_string(width) + ", \"height\": " + std::to_string(height) +
        ", \"output\": \"out/{scene}_{frame:02}.png\"},\n \"renders\": [\n"
        "  {\"synthetic\": \"quads:3:tex\", \"camera\": {\"orbit\": {\"frames\": 12}}},\n"
        "  {\"synthetic\": \"sphere:400\", \"camera\": {\"orbit\": {\"frames\": 12}}, \"shading\": "
        "\"gouraud\"}]}\n";
    const clr::batch::Job job =
        clr::batch::parse_job(job_text, (dir / "job.json").string(), dir.path.string());
    struct Quiet : clr::batch::Observer {
        void started(size_t, size_t) override {}
        void message(const std::string&) override {}
        void frame_done(const clr::batch::FrameResult&) override {}
    } quiet;
    clr::batch::RunOptions options;
    options.write_outputs = false;
    const clr::batch::RunSummary summary = clr::batch::run_job(job, options, quiet);
    REQUIRE(summary.rendered == 24);
    // Both specialisations were compiled and cached during the job (the job does not wait for
    // them, but ends only when the compiles it started have).
    CHECK(cached_per_group()["shading"] == 3);
    // Per render, frames say which program they ran: general until the specialisation was
    // ready, specialised from then on.
    std::map<int, std::vector<std::string>> programs;
    for (const clr::batch::FrameResult& r : summary.results)
        programs[job.frames[r.job_frame].render].push_back(r.program);
    for (const auto& [render, list] : programs) {
        INFO("render " << render);
        REQUIRE(list.size() == 12);
        for (size_t i = 1; i < list.size(); ++i)
            if (list[i - 1] == "specialised") CHECK(list[i] == "specialised");
    }
    // The first frame cannot wait for a compile of seconds: it ran the cached general program.
    CHECK(programs[0].front() == "general");
    const auto report = clr::batch::make_report(job, summary);
    CHECK(report.at("frames").at(0).at("program") == "general");
    // The images equal the same frames rendered with each specialisation from the start.
    options.write_outputs = true;
    options.warm_programs = false;
    TempDir again;
    const clr::batch::Job copy =
        clr::batch::parse_job(job_text, (again / "job.json").string(), again.path.string());
    REQUIRE(clr::batch::run_job(copy, options, quiet).rendered == 24);
    options.warm_programs = true;
    const clr::batch::Job warmed =
        clr::batch::parse_job(job_text, (dir / "job.json").string(), dir.path.string());
    // PoCL's cache now holds both specialisations, so their compile races the first frames: the
    // job is run again (a few times at most) until some frames ran the general program, so that
    // the images compared below mix both programs.
    size_t general_frames = 0;
    for (int attempt = 0; attempt < 8 && general_frames == 0; ++attempt) {
        clr::clear_program_cache();
        load_and_render(clr::make_synthetic_scene("sphere:8", 48, 32), general,
                        clr::ProgramPolicy::Specialised);
        const clr::batch::RunSummary written = clr::batch::run_job(warmed, options, quiet);
        REQUIRE(written.rendered == 24);
        for (const clr::batch::FrameResult& r : written.results) general_frames += r.program == "general";
    }
    CHECK(general_frames > 0);
    for (const clr::batch::FrameTask& f : warmed.frames) {
        const fs::path relative = fs::relative(f.output, dir.path);
        INFO(relative);
        CHECK(test_support::read_file(f.output) == test_support::read_file((again.path / relative).string()));
    }
}
