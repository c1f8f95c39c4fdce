// clraster_module.cpp: the native part of the Python package (clraster._clraster), a thin layer
// over the public C++ API (include/clraster/): frames come back as NumPy arrays that own the
// pipeline's readback buffers (no copy), and rendering releases the GIL.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <map>
#include <string>
#include <vector>

#include "clraster/clraster.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

PyObject* error_type = nullptr;  // clraster.Error: RuntimeError and ValueError

// An array that owns `values` (moved to the heap, freed with the array): no copy of the pixels.
template <typename T>
nb::object owning_array(std::vector<T>&& values, std::initializer_list<size_t> shape) {
    auto* owned = new std::vector<T>(std::move(values));
    nb::capsule owner(owned, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
    return nb::cast(nb::ndarray<nb::numpy, T>(owned->data(), shape, owner));
}

clraster::ColorFormat color_format(const std::optional<std::string>& color) {
    if (!color) return clraster::ColorFormat::None;
    if (*color == "srgb8") return clraster::ColorFormat::Srgb8;
    if (*color == "linear") return clraster::ColorFormat::LinearFloat;
    throw clraster::Error("color '" + *color + "': expected 'srgb8', 'linear' or None");
}

// The frame's planes by name, each an array of image rows (top row first).
nb::dict frame_arrays(clraster::Image&& image) {
    const size_t h = size_t(image.height), w = size_t(image.width);
    nb::dict out;
    if (!image.rgba8.empty()) out["color"] = owning_array(std::move(image.rgba8), {h, w, 4});
    if (!image.linear.empty()) out["color"] = owning_array(std::move(image.linear), {h, w, 4});
    if (!image.depth.empty()) out["depth"] = owning_array(std::move(image.depth), {h, w});
    if (!image.window_depth.empty())
        out["window_depth"] = owning_array(std::move(image.window_depth), {h, w});
    if (!image.normal.empty()) out["normal"] = owning_array(std::move(image.normal), {h, w, 3});
    if (!image.triangle.empty()) out["triangle"] = owning_array(std::move(image.triangle), {h, w});
    if (!image.material.empty()) out["material"] = owning_array(std::move(image.material), {h, w});
    if (!image.coverage.empty()) out["coverage"] = owning_array(std::move(image.coverage), {h, w});
    const clraster::FrameStats& s = image.stats;
    nb::dict stats;
    stats["frame_ms"] = s.frame_ms;
    stats["compile_ms"] = s.compile_ms;
    stats["upload_ms"] = s.upload_ms;
    stats["program_from_cache"] = s.program_from_cache;
    stats["program"] = s.general_program ? "general" : "specialised";
    stats["triangles"] = s.triangles;
    stats["device_bytes"] = s.device_bytes;
    out["stats"] = stats;
    return out;
}

}  // namespace

NB_MODULE(_clraster, m) {
    m.doc() = "clraster's native module; use the clraster package.";
    error_type = PyErr_NewExceptionWithDoc(
        "clraster.Error", "Any clraster failure: one line naming the file, option or device at fault.",
        nb::make_tuple(nb::handle(PyExc_RuntimeError), nb::handle(PyExc_ValueError)).release().ptr(),
        nullptr);
    m.attr("Error") = nb::handle(error_type);
    nb::register_exception_translator([](const std::exception_ptr& p, void*) {
        try {
            std::rethrow_exception(p);
        } catch (const clraster::Error& e) {
            PyErr_SetString(error_type, e.what());
        }
    });

    m.def("version", &clraster::version, "The library's version, \"MAJOR.MINOR.PATCH\".");

    nb::class_<clraster::Device>(m, "Device", "One OpenCL device, as `clraster devices` lists it.")
        .def_ro("index", &clraster::Device::index)
        .def_ro("name", &clraster::Device::name)
        .def_ro("platform", &clraster::Device::platform)
        .def_ro("version", &clraster::Device::version)
        .def_ro("driver", &clraster::Device::driver)
        .def_ro("type", &clraster::Device::type, "'cpu', 'gpu', 'accelerator' or 'other'")
        .def_ro("int64_atomics", &clraster::Device::int64_atomics)
        .def_ro("global_memory_bytes", &clraster::Device::global_memory_bytes)
        .def_ro("max_allocation_bytes", &clraster::Device::max_allocation_bytes)
        .def_ro("compute_units", &clraster::Device::compute_units)
        .def_ro("label", &clraster::Device::label)
        .def("__repr__", [](const clraster::Device& d) {
            return "<clraster.Device " + std::to_string(d.index) + ": " + d.label + ">";
        });
    m.def("devices", &clraster::devices, "Every OpenCL device of every platform, in platform order.");

    nb::class_<clraster::AnimationInfo>(m, "AnimationInfo")
        .def_ro("name", &clraster::AnimationInfo::name)
        .def_ro("start", &clraster::AnimationInfo::start)
        .def_ro("end", &clraster::AnimationInfo::end);

    nb::class_<clraster::Scene>(m, "Scene", "A glTF 2.0 or synthetic scene, immutable once made.")
        .def_static("load", &clraster::Scene::load, "path"_a,
                    "Loads a .gltf or .glb file; raises clraster.Error naming the file and the problem.")
        .def_static(
            "load_bytes",
            [](nb::bytes data, const std::string& name, const std::string& base_dir) {
                return clraster::Scene::load_from_memory(data.c_str(), data.size(), name, base_dir);
            },
            "data"_a, "name"_a, "base_dir"_a = ".",
            "A .gltf or .glb file's bytes: `name` stands for the file in messages and decides the format; "
            "relative URIs resolve in base_dir.")
        .def_static("synthetic", &clraster::Scene::synthetic, "spec"_a,
                    "A benchmark scene: 'sphere:N', 'sphere:N:tex', 'quads:L', 'quads:L:tex'.")
        .def_prop_ro("source", &clraster::Scene::source)
        .def_prop_ro("triangle_count", &clraster::Scene::triangle_count)
        .def_prop_ro("camera_count", &clraster::Scene::camera_count)
        .def_prop_ro("animations", &clraster::Scene::animations)
        .def_prop_ro("warnings", &clraster::Scene::warnings)
        .def("__repr__", [](const clraster::Scene& s) {
            return "<clraster.Scene " + s.source() + ": " + std::to_string(s.triangle_count()) +
                   " triangles>";
        });

    nb::class_<clraster::Camera>(m, "Camera",
                                 "The auto-fit camera, a glTF camera of the scene, or a look-at camera.")
        .def_static("auto", &clraster::Camera::automatic)
        .def_static("gltf", &clraster::Camera::gltf, "index"_a)
        .def_static(
            "look_at", &clraster::Camera::look_at, "eye"_a, "target"_a,
            "up"_a = std::array<float, 3>{0.0f, 1.0f, 0.0f}, "yfov"_a = 45.0f, "near"_a = 0.0f,
            "far"_a = 0.0f,
            "Looking from eye at target; yfov in degrees; near = |eye - target| / 100 and far = |eye - "
            "target| x 10 where 0.");

    m.def(
        "render_options",
        [] {
            std::vector<std::map<std::string, std::string>> out;
            for (const clraster::OptionInfo& o : clraster::Settings::options())
                out.push_back({{"name", o.name},
                               {"form", o.value_form},
                               {"help", o.help},
                               {"default", o.default_value}});
            return out;
        },
        "Every render option (the table behind `clraster render --help`): name, form, help, default.");

    nb::class_<clraster::Renderer>(m, "NativeRenderer")
        .def(nb::init<const std::string&>(), "device"_a = "")
        .def_prop_ro("device", &clraster::Renderer::device)
        .def(
            "render",
            [](clraster::Renderer& renderer, const clraster::Scene& scene, const clraster::Camera& camera,
               const std::vector<std::pair<std::string, std::string>>& settings,
               const std::optional<std::string>& color, const std::string& aov, std::optional<double> time) {
                clraster::RenderOptions options;
                options.camera = camera;
                for (const auto& [name, value] : settings) options.settings.set(name, value);
                options.color = color_format(color);
                if (!aov.empty()) options.passes = clraster::parse_passes(aov);
                options.time = time;
                clraster::Image image;
                {
                    nb::gil_scoped_release release;
                    image = renderer.render(scene, options);
                }
                return frame_arrays(std::move(image));
            },
            "scene"_a, "camera"_a, "settings"_a, "color"_a, "aov"_a, "time"_a.none())
        .def(
            "visibility",
            [](clraster::Renderer& renderer) {
                std::vector<uint64_t> keys = renderer.visibility();
                const size_t h = size_t(renderer.frame_height()), w = size_t(renderer.frame_width());
                return owning_array(std::move(keys), {h, w});
            },
            "The last frame's visibility keys, (depth bits << 32) | triangle, window rows (row 0 at the "
            "bottom).")
        .def(
            "clip_positions",
            [](clraster::Renderer& renderer) {
                std::vector<float> clip = renderer.clip_positions();
                const size_t n = clip.size() / 4;
                return owning_array(std::move(clip), {n, 4});
            },
            "The last frame's clip-space positions, x y z w per transformed vertex (draws end to end).");
}
