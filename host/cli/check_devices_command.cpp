// check_devices_command.cpp: clraster check-devices SCENE... renders each scene on every OpenCL
// device and compares the results against the first device.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_common.h"
#include "common/error.h"
#include "common/json_reader.h"
#include "pipeline/opencl_device.h"
#include "pipeline/renderer.h"
#include "scene/camera.h"
#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"

namespace cli {

using clr::Error;

namespace {

const char* kCheckDevicesHelp =
    "Renders each scene on every OpenCL device (or those of --devices) and prints, per device: compile\n"
    "time, median frame time, and the difference against the first device: pixels whose 8-bit sRGB\n"
    "colour differs, the largest difference in code values, and whether the visibility buffers are\n"
    "bit-identical. Exits 1 when a device fails, its visibility buffer differs, or its colour differs\n"
    "by more than --tolerance.";

struct CheckDevicesArgs {
    std::vector<std::string> scenes;
    std::string synthetic;
    TextOption width, height, frames, devices, device, tolerance;
    bool json = false, no_cache = false;
};

constexpr int kDefaultTolerance = 1;

// One scene on one device.
struct DeviceRun {
    std::string scene;  // for display
    clr::DeviceInfo device;
    bool failed = false;
    std::string error;  // first line of the failure
    double compile_ms = 0.0, frame_ms = 0.0;
    bool from_cache = false;
    bool reference = false;       // the run the others are compared with
    size_t pixels_differing = 0;  // pixels with any 8-bit RGB channel different
    int max_abs_error = 0;        // largest 8-bit channel difference
    bool visibility_identical = false;
    size_t visibility_pixels_differing = 0;
    bool within_tolerance = true;
};

// What the reference device produced for the current scene.
struct ReferenceImage {
    bool present = false;
    std::vector<uint64_t> visibility;
    std::vector<uint8_t> rgba8;
};

struct SceneSource {
    std::string display;  // file name or synthetic spec
    std::string path;     // empty for a synthetic scene
    std::string synthetic;
};

std::string first_line(const std::string& s) {
    return s.substr(0, s.find('\n'));
}

// The .gltf/.glb files directly inside `dir`, in name order.
std::vector<std::filesystem::path> gltf_files_in(const std::filesystem::path& dir) {
    namespace fs = std::filesystem;
    std::vector<fs::path> files;
    std::error_code ec;
    for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
        std::string ext = entry.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
        if (entry.is_regular_file(ec) && (ext == ".gltf" || ext == ".glb")) files.push_back(entry.path());
    }
    if (ec) throw Error(dir.string() + ": " + ec.message());
    std::sort(files.begin(), files.end());
    return files;
}

// Files given directly; for a directory, the .gltf/.glb files inside it or, when it has none,
// inside each of its subdirectories (scenes/ holds one folder per scene).
std::vector<SceneSource> scene_sources(const CheckDevicesArgs& args) {
    namespace fs = std::filesystem;
    std::vector<SceneSource> out;
    for (const std::string& arg : args.scenes) {
        std::error_code ec;
        if (!fs::is_directory(arg, ec)) {
            out.push_back({fs::path(arg).filename().string(), arg, ""});
            continue;
        }
        std::vector<fs::path> files = gltf_files_in(arg);
        if (files.empty()) {
            std::vector<fs::path> folders;
            for (const fs::directory_entry& entry : fs::directory_iterator(arg, ec))
                if (entry.is_directory(ec)) folders.push_back(entry.path());
            std::sort(folders.begin(), folders.end());
            for (const fs::path& folder : folders)
                for (const fs::path& f : gltf_files_in(folder)) files.push_back(f);
        }
        if (files.empty())
            throw Error(arg + ": no .gltf or .glb file in this directory or its subdirectories");
        for (const fs::path& f : files) out.push_back({f.filename().string(), f.string(), ""});
    }
    if (!args.synthetic.empty()) out.push_back({args.synthetic, "", args.synthetic});
    if (out.empty()) throw Error("check-devices: no SCENE given (see --help)");
    return out;
}

std::vector<clr::DeviceInfo> chosen_devices(const std::string& list) {
    if (list.empty()) {
        std::vector<clr::DeviceInfo> all = clr::list_devices();
        if (all.empty()) throw Error("OpenCL: no platform or device found (is pocl-opencl-icd installed?)");
        return all;
    }
    std::vector<clr::DeviceInfo> out;
    std::stringstream ss(list);
    std::string choice;
    while (std::getline(ss, choice, ',')) {
        if (choice.empty()) throw Error("--devices '" + list + "': empty entry");
        clr::DeviceInfo d = clr::select_device(choice);
        bool duplicate =
            std::any_of(out.begin(), out.end(), [&](const clr::DeviceInfo& o) { return o.index == d.index; });
        if (!duplicate) out.push_back(d);
    }
    return out;
}

// Renders one scene on one device and compares it with (or makes it) the reference.
DeviceRun run_on_device(const clr::Scene& scene, const std::string& display, const clr::View& view,
                        const clr::DeviceInfo& device, const clr::RenderSettings& settings, int frames,
                        int tolerance, ReferenceImage& reference) {
    DeviceRun run;
    run.scene = display;
    run.device = device;
    std::vector<uint64_t> visibility;
    std::vector<uint8_t> rgba8;
    try {
        clr::Renderer renderer(device);
        renderer.load(scene, settings);
        run.compile_ms = renderer.compile_ms();
        run.from_cache = renderer.program_from_cache();
        renderer.render(view);  // warm-up: first launches pay per-size specialisation
        std::vector<double> frame_ms;
        for (int i = 0; i < frames; ++i) frame_ms.push_back(renderer.render(view).frame_ms);
        run.frame_ms = median(frame_ms);
        visibility = renderer.read_visibility();
        rgba8 = renderer.read_rgba8();
    } catch (const cl::Error& e) {
        run.failed = true;
        run.error = clr::describe_cl_error(e, device);
    } catch (const std::exception& e) {
        run.failed = true;
        run.error = first_line(e.what());
        // A kernel build failure carries its build log after the first line: show it once.
        if (run.error != e.what())
            std::cerr << "clraster: " << display << " on " << device.label() << ": " << e.what() << "\n";
    }
    if (run.failed) return run;
    if (!reference.present) {
        reference.present = true;
        reference.visibility = std::move(visibility);
        reference.rgba8 = std::move(rgba8);
        run.reference = true;
        run.visibility_identical = true;
        return run;
    }
    run.visibility_identical = visibility == reference.visibility;
    for (size_t p = 0; p < visibility.size(); ++p)
        run.visibility_pixels_differing += visibility[p] != reference.visibility[p];
    for (size_t p = 0; p + 3 < rgba8.size(); p += 4) {
        int worst = 0;
        for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(int(rgba8[p + c]) - int(reference.rgba8[p + c])));
        run.pixels_differing += worst > 0;
        run.max_abs_error = std::max(run.max_abs_error, worst);
    }
    run.within_tolerance = run.max_abs_error <= tolerance;
    return run;
}

bool run_passes(const DeviceRun& r) {
    return !r.failed && r.visibility_identical && r.within_tolerance;
}

void print_table(const std::vector<DeviceRun>& runs) {
    std::vector<std::vector<std::string>> rows = {{"scene", "device", "compile ms", "median frame ms",
                                                   "pixels differing", "max abs error",
                                                   "visibility identical"}};
    char buf[64];
    for (const DeviceRun& r : runs) {
        std::vector<std::string> row = {r.scene,
                                        std::to_string(r.device.index) + ": " + r.device.device_name};
        if (r.failed) {
            row.push_back("failed: " + r.error);
            rows.push_back(row);
            continue;
        }
        std::snprintf(buf, sizeof buf, "%.1f%s", r.compile_ms, r.from_cache ? " (cached)" : "");
        row.push_back(buf);
        std::snprintf(buf, sizeof buf, "%.2f", r.frame_ms);
        row.push_back(buf);
        if (r.reference) {
            row.insert(row.end(), {"reference", "reference", "reference"});
        } else {
            row.push_back(std::to_string(r.pixels_differing));
            row.push_back(std::to_string(r.max_abs_error) +
                          (r.within_tolerance ? "" : " (beyond tolerance)"));
            row.push_back(r.visibility_identical
                              ? "yes"
                              : "no (" + std::to_string(r.visibility_pixels_differing) + " pixels)");
        }
        rows.push_back(row);
    }
    std::vector<size_t> width(rows[0].size(), 0);
    for (const auto& row : rows)
        for (size_t c = 0; c + 1 < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    for (const auto& row : rows) {
        std::string line;
        for (size_t c = 0; c < row.size(); ++c) {
            line += row[c];
            if (c + 1 < row.size()) line += std::string(width[c] - row[c].size() + 2, ' ');
        }
        std::cout << line << "\n";
    }
}

void print_json(const std::vector<DeviceRun>& runs, int width, int height, int frames, int tolerance,
                bool pass) {
    using clr::json::Json;
    Json out = Json::object();
    out["width"] = width;
    out["height"] = height;
    out["frames"] = frames;
    out["tolerance"] = tolerance;
    out["pass"] = pass;
    Json list = Json::array();
    for (const DeviceRun& r : runs) {
        Json run = Json::object();
        run["scene"] = r.scene;
        run["device_index"] = r.device.index;
        run["device"] = r.device.device_name;
        run["platform"] = r.device.platform_name;
        run["status"] = r.failed ? "failed" : "ok";
        if (r.failed) {
            run["error"] = r.error;
        } else {
            run["compile_ms"] = clr::json::round_ms(r.compile_ms);
            run["program_from_cache"] = r.from_cache;
            run["frame_ms_median"] = clr::json::round_ms(r.frame_ms);
            run["reference"] = r.reference;
            run["pixels_differing"] = r.pixels_differing;
            run["max_abs_error"] = r.max_abs_error;
            run["visibility_identical"] = r.visibility_identical;
            run["visibility_pixels_differing"] = r.visibility_pixels_differing;
            run["pass"] = run_passes(r);
        }
        list.push_back(run);
    }
    out["runs"] = list;
    std::cout << clr::json::dump(out, -1) << "\n";
}

int run_check_devices(const CheckDevicesArgs& args) {
    clr::RenderSettings settings;
    settings.width = args.width.given() ? parse_int(args.width.text, "--width", 1, CLR_MAX_VIEWPORT) : 320;
    settings.height =
        args.height.given() ? parse_int(args.height.text, "--height", 1, CLR_MAX_VIEWPORT) : 240;
    const int frames = args.frames.given() ? parse_int(args.frames.text, "--frames", 1, 100000) : 3;
    const int tolerance =
        args.tolerance.given() ? parse_int(args.tolerance.text, "--tolerance", 0, 255) : kDefaultTolerance;
    if (args.devices.given() && args.device.given())
        throw Error("give either --devices or --device, not both");
    const std::string device_list = args.devices.given() ? args.devices.text : args.device.text;
    const bool json = args.json;
    // An empty cache directory turns clraster's program cache off (host/pipeline/opencl_device.cpp), and
    // PoCL keeps a kernel cache of its own; both are read when OpenCL is first used, below.
    if (args.no_cache) {
        setenv("CLRASTER_CACHE_DIR", "", 1);
        setenv("POCL_KERNEL_CACHE", "0", 1);
    }

    std::vector<SceneSource> sources = scene_sources(args);
    std::vector<clr::DeviceInfo> devices = chosen_devices(device_list);
    if (!json)
        std::printf(
            "check-devices: %dx%d, median of %d frame%s after a warm-up, tolerance %d code value%s (8-bit "
            "sRGB)\n",
            settings.width, settings.height, frames, frames == 1 ? "" : "s", tolerance,
            tolerance == 1 ? "" : "s");

    std::vector<DeviceRun> runs;
    for (const SceneSource& source : sources) {
        clr::Scene scene = source.path.empty()
                               ? clr::make_synthetic_scene(source.synthetic, settings.width, settings.height)
                               : clr::load_gltf(source.path);
        print_warnings(scene);
        clr::View view = clr::make_view(scene, clr::kAutoCamera, settings.width, settings.height);
        ReferenceImage reference;
        for (const clr::DeviceInfo& device : devices)
            runs.push_back(
                run_on_device(scene, source.display, view, device, settings, frames, tolerance, reference));
    }
    size_t bad =
        size_t(std::count_if(runs.begin(), runs.end(), [](const DeviceRun& r) { return !run_passes(r); }));
    if (json) {
        print_json(runs, settings.width, settings.height, frames, tolerance, bad == 0);
    } else {
        print_table(runs);
        if (bad == 0)
            std::printf("all devices agree: visibility bit-identical, colour within %d\n", tolerance);
        else
            std::printf("%zu of %zu runs failed or differ beyond the tolerance\n", bad, runs.size());
    }
    return bad == 0 ? 0 : 1;
}

}  // namespace

CommandRun define_check_devices(CLI::App& command) {
    auto args = std::make_shared<CheckDevicesArgs>();
    command.footer(kCheckDevicesHelp);
    add_positional(command, "SCENE", args->scenes,
                   ".gltf/.glb file, or a directory: the .gltf/.glb files in it (or, if none, in each of its "
                   "subdirectories, as in scenes/)");
    command
        .add_option("--synthetic", args->synthetic,
                    "also a built-in scene: sphere:N, quads:L (CONVENTIONS.md)")
        ->type_name("SPEC");
    add_text_option(command, args->width, "--width", "W",
                    "image width (default 320, small enough for the Oclgrind simulator)");
    add_text_option(command, args->height, "--height", "H", "image height (default 240)");
    add_text_option(command, args->frames, "--frames", "N",
                    "timed frames after one warm-up frame (default 3)");
    add_text_option(
        command, args->devices, "--devices", "LIST",
        "comma-separated device indices or name substrings (see 'clraster devices'); default every "
        "device");
    add_text_option(command, args->device, "--device", "LIST", "the same as --devices");
    add_text_option(
        command, args->tolerance, "--tolerance", "T",
        "largest colour difference allowed, in 8-bit code values (default 1: visibility is exact "
        "integer and float-bit work, so it must match bit for bit; shading calls pow, sqrt and "
        "divisions whose last-ulp results may differ between OpenCL implementations: a few ulps are "
        "far below the spacing of the 8-bit levels, so they move a channel across at most one "
        "rounding boundary)");
    command.add_flag(
        "--no-cache", args->no_cache,
        "compile every program from source (real compile times): no clraster program cache, and no "
        "PoCL kernel cache (POCL_KERNEL_CACHE=0)");
    command.add_flag("--json", args->json, "one JSON object instead of the table");
    return [args] { return run_check_devices(*args); };
}

}  // namespace cli
