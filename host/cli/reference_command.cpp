// reference_command.cpp: the hidden command `clraster reference-render SCENE -o OUT`: renders a
// scene with the double-precision oracle (host/oracle/reference_renderer.h) instead of the pipeline, for
// scripts/accuracy-report and scripts/speed-vs-error. Same camera, lights and size options as
// `render`; --samples N renders the oracle at k W x k H (N = k x k) and box-filters on the host.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "cli/cli_common.h"
#include "common/error.h"
#include "oracle/reference_renderer.h"
#include "output/image_output.h"
#include "scene/camera.h"

namespace cli {

using clr::Error;

namespace {

struct ReferenceArgs {
    std::string scene, synthetic;
    TextOption output, ids;
    SettingsOptions settings;
    PoseOptions pose;
};

// Each output pixel the mean of its k x k samples (window rows), in double.
std::vector<glm::dvec3> box_filter(const std::vector<glm::dvec3>& samples, int width, int height, int k) {
    std::vector<glm::dvec3> out(size_t(width) * size_t(height), glm::dvec3(0.0));
    const size_t sample_width = size_t(width) * size_t(k);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            glm::dvec3 sum(0.0);
            for (int j = 0; j < k; ++j)
                for (int i = 0; i < k; ++i)
                    sum += samples[(size_t(y) * size_t(k) + size_t(j)) * sample_width +
                                   size_t(x) * size_t(k) + size_t(i)];
            out[size_t(y) * size_t(width) + size_t(x)] = sum / double(k * k);
        }
    return out;
}

int run_reference_render(const ReferenceArgs& args) {
    const std::string output = checked_output_path(args.output.text, "reference-render");
    clr::RenderSettings settings;
    const clr::batch::CameraSpec camera = read_settings_options(args.settings, settings);
    if (args.ids.given() && settings.samples > 1)
        throw Error("--ids: triangle ids need --samples 1 (they are per sample, not per pixel)");

    clr::Scene scene = load_scene(args.scene, args.synthetic, settings.width, settings.height);
    print_warnings(scene);
    apply_pose_options(args.pose, scene);
    clr::validate_scene(scene);
    clr::View view = clr::batch::make_frame_view(scene, camera, 0, settings.width, settings.height);
    // The same camera over a k-times-larger viewport (make_view depends on the aspect ratio only,
    // and k W / k H rounds to the same float as W / H since k is a power of two).
    const int k = clr::samples_per_axis(settings.samples, true);
    clr::RenderSettings grid = settings;
    grid.width = settings.width * k;
    grid.height = settings.height * k;
    grid.samples = 1;
    clr::ReferenceFrame frame = clr::reference_render(scene, view, grid);
    if (k > 1) frame.color = box_filter(frame.color, settings.width, settings.height, k);

    const int w = settings.width, h = settings.height;
    auto window_index = [&](int x, int image_row) {
        return size_t(h - 1 - image_row) * size_t(w) + size_t(x);
    };
    if (clr::encoding_for_path(output) == clr::ImageEncoding::LinearFloat) {
        std::vector<float> rgba(size_t(w) * size_t(h) * 4, 1.0f);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c)
                    rgba[(size_t(y) * size_t(w) + size_t(x)) * 4 + size_t(c)] =
                        float(frame.color[window_index(x, y)][c]);
        clr::write_image_float(output, w, h, 4, rgba.data());
    } else {
        std::vector<uint8_t> rgb(size_t(w) * size_t(h) * 3);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c)
                    rgb[(size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c)] =
                        clr::reference_srgb8(frame.color[window_index(x, y)][c]);
        clr::write_image_u8(output, w, h, 3, rgb.data());
    }
    if (args.ids.given()) {
        std::vector<uint32_t> ids(size_t(w) * size_t(h));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                ids[size_t(y) * size_t(w) + size_t(x)] = frame.visibility.triangle[window_index(x, y)];
        std::ofstream file(args.ids.text, std::ios::binary);
        file.write(reinterpret_cast<const char*>(ids.data()), std::streamsize(ids.size() * 4));
        if (!file) throw Error(args.ids.text + ": cannot write the id buffer");
    }
    return 0;
}

}  // namespace

CommandRun define_reference_render(CLI::App& command) {
    auto args = std::make_shared<ReferenceArgs>();
    args->settings.allow_64_samples = true;
    command.description(
        "Renders with the double-precision reference renderer (the test oracle), not the pipeline.");
    add_scene_options(command, args->scene, args->synthetic);
    add_text_option(command, args->output, "-o,--output", "OUT",
                    ".png .tif ... (8-bit sRGB, exactly rounded) or .exr (linear float)");
    add_settings_options(command, args->settings, {"width", "height", "light", "samples"});
    add_pose_options(command, args->pose);
    args->settings.values.at("samples").option->description(
        "samples per pixel on an ordered 1x1, 2x2, 4x4 or 8x8 grid, box-filtered in linear light, in double "
        "(default 1)");
    args->settings.values.at("samples").option->type_name("1|4|16|64");
    add_text_option(command, args->ids, "--ids", "FILE",
                    "also write the triangle id of every pixel: raw little-endian uint32, rows top first, "
                    "4294967295 where empty");
    return [args] { return run_reference_render(*args); };
}

}  // namespace cli
