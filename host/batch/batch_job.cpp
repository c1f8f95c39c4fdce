// batch_job.cpp: job files -> validated renders and frames, and the runner that renders them.
#include "batch/batch_job.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "batch/slurm_shard.h"
#include "scene/gltf_loader.h"
#include "output/image_output.h"
#include "pipeline/opencl_device.h"
#include "scene/synthetic_scenes.h"

namespace clr::batch {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kPi = 3.14159265358979323846;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The problems of one job file, each "JOB: where: what".
class Problems {
  public:
    explicit Problems(std::string job) : job_(std::move(job)) {}
    void add(const std::string& where, const std::string& what) {
        list_.push_back(job_ + ": " + (where.empty() ? "" : where + ": ") + what);
    }
    bool empty() const { return list_.empty(); }
    const std::vector<std::string>& list() const { return list_; }

  private:
    std::string job_;
    std::vector<std::string> list_;
};

// Levenshtein distance, for "did you mean" on unknown keys.
size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diagonal = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            size_t above = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

std::string number_text(double n) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%g", n);
    return buffer;
}

// ", found a string" / ", found 3.5": the tail of a type or range message.
std::string found(const json::Value& v) {
    if (v.is(json::Type::Number)) return ", found " + number_text(v.as_number());
    if (v.is(json::Type::String)) return ", found '" + v.as_string() + "'";
    return std::string(", found ") + json::describe(v.type());
}

void check_keys(const json::Value& object, const std::string& where, const std::vector<std::string>& known,
                Problems& problems) {
    for (const json::Member& m : object.members()) {
        if (std::find(known.begin(), known.end(), m.key) != known.end()) continue;
        std::string closest;
        size_t closest_distance = 3;  // suggest only near misses
        for (const std::string& k : known) {
            size_t d = edit_distance(m.key, k);
            if (d < closest_distance) {
                closest_distance = d;
                closest = k;
            }
        }
        problems.add(where, "unknown key '" + m.key + "'" +
                                (closest.empty() ? "" : " (did you mean '" + closest + "'?)"));
    }
}

bool get_integer(const json::Value& v, const std::string& where, long lo, long hi, Problems& problems,
                 int* out) {
    bool ok = v.is(json::Type::Number) && v.as_number() == std::floor(v.as_number()) &&
              v.as_number() >= double(lo) && v.as_number() <= double(hi);
    if (!ok) {
        problems.add(
            where, "expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + found(v));
        return false;
    }
    *out = int(v.as_number());
    return true;
}

// A finite number in (lo, hi) (open ends: the camera limits are exclusive).
bool get_number(const json::Value& v, const std::string& where, double lo, double hi,
                const std::string& range_text, Problems& problems, float* out) {
    bool ok =
        v.is(json::Type::Number) && std::isfinite(v.as_number()) && v.as_number() > lo && v.as_number() < hi;
    if (!ok) {
        problems.add(where, "expected " + range_text + found(v));
        return false;
    }
    *out = float(v.as_number());
    return true;
}

template <typename T>
bool get_word(const json::Value& v, const std::string& where,
              const std::vector<std::pair<std::string, T>>& words, Problems& problems, T* out) {
    if (v.is(json::Type::String))
        for (const auto& [word, value] : words)
            if (v.as_string() == word) {
                *out = value;
                return true;
            }
    std::string expected;
    for (size_t i = 0; i < words.size(); ++i)
        expected += (i == 0 ? "" : i + 1 == words.size() ? " or " : ", ") + ("'" + words[i].first + "'");
    problems.add(where, "expected " + expected + found(v));
    return false;
}

bool get_vec3(const json::Value& v, const std::string& where, Problems& problems, glm::vec3* out) {
    bool ok = v.is(json::Type::Array) && v.items().size() == 3;
    for (size_t i = 0; ok && i < 3; ++i)
        ok = v.items()[i].is(json::Type::Number) && std::isfinite(float(v.items()[i].as_number()));
    if (!ok) {
        problems.add(where, "expected an array of 3 numbers [x, y, z]" +
                                (v.is(json::Type::Array) ? std::string() : found(v)));
        return false;
    }
    for (int i = 0; i < 3; ++i) (*out)[i] = float(v.items()[size_t(i)].as_number());
    return true;
}

// What a render inherits from "defaults" and may set itself.
struct SettingsSpec {
    RenderSettings settings;
    std::vector<AovPass> aovs;
    std::string output_pattern;
};

const std::vector<std::string> kSettingKeys = {"width",    "height",  "shading", "light",  "filter",
                                               "specular", "ambient", "aov",     "output", "samples"};

void apply_settings(const json::Value& object, const std::string& where, SettingsSpec& spec,
                    Problems& problems) {
    RenderSettings& s = spec.settings;
    for (const json::Member& m : object.members()) {
        const std::string at = where + "." + m.key;
        const json::Value& v = m.value;
        if (m.key == "width") {
            get_integer(v, at, 1, CLR_MAX_VIEWPORT, problems, &s.width);
        } else if (m.key == "height") {
            get_integer(v, at, 1, CLR_MAX_VIEWPORT, problems, &s.height);
        } else if (m.key == "shading") {
            get_word<ShadingMode>(v, at,
                                  {{"phong", ShadingMode::Phong},
                                   {"gouraud", ShadingMode::Gouraud},
                                   {"flat", ShadingMode::Flat}},
                                  problems, &s.shading);
        } else if (m.key == "light") {
            get_word<LightMode>(v, at, {{"scene", LightMode::Scene}, {"headlight", LightMode::Headlight}},
                                problems, &s.light);
        } else if (m.key == "filter") {
            get_word<FilterChoice>(v, at,
                                   {{"sampler", FilterChoice::Sampler},
                                    {"nearest", FilterChoice::Nearest},
                                    {"bilinear", FilterChoice::Bilinear},
                                    {"trilinear", FilterChoice::Trilinear}},
                                   problems, &s.filter);
        } else if (m.key == "specular") {
            if (v.is(json::Type::Bool))
                s.specular = v.as_bool();
            else
                get_word<bool>(v, at, {{"on", true}, {"off", false}}, problems, &s.specular);
        } else if (m.key == "samples") {
            const double n = v.is(json::Type::Number) ? v.as_number() : 0.0;
            if (n == 1.0 || n == 4.0 || n == 16.0)
                s.samples = int(n);
            else
                problems.add(at, samples_problem(0, 1, 1) + found(v));
        } else if (m.key == "ambient") {
            if (!v.is(json::Type::Number) || !(v.as_number() >= 0.0) || !std::isfinite(v.as_number()))
                problems.add(at, "expected a number >= 0" + found(v));
            else
                s.ambient = float(v.as_number());
        } else if (m.key == "aov") {
            std::string list;
            bool ok = v.is(json::Type::String);
            if (ok) list = v.as_string();
            if (v.is(json::Type::Array)) {
                ok = true;
                for (const json::Value& item : v.items()) {
                    ok = ok && item.is(json::Type::String);
                    if (ok) list += (list.empty() ? "" : ",") + item.as_string();
                }
                if (v.items().empty()) ok = false;
            }
            if (!ok) {
                problems.add(
                    at, "expected a list of passes, \"depth,normal\" or [\"depth\", \"normal\"]" + found(v));
                continue;
            }
            try {
                spec.aovs = parse_aov_list(list);
            } catch (const Error& e) {
                problems.add(at, e.what());
            }
        } else if (m.key == "output") {
            if (!v.is(json::Type::String) || v.as_string().empty())
                problems.add(
                    at, "expected a file name pattern such as \"frames/{scene}_{frame:04}.png\"" + found(v));
            else
                spec.output_pattern = v.as_string();
        }
    }
}

bool parse_camera(const json::Value& v, const std::string& at, Problems& problems, CameraSpec* camera) {
    if (v.is(json::Type::String) && v.as_string() == "auto") {
        camera->kind = CameraSpec::Kind::Auto;
        return true;
    }
    if (v.is(json::Type::Number)) {
        camera->kind = CameraSpec::Kind::Gltf;
        return get_integer(v, at, 0, 1 << 30, problems, &camera->gltf_index);
    }
    if (!v.is(json::Type::Object)) {
        problems.add(at,
                     "expected \"auto\", a glTF camera index, a look-at object {\"eye\", \"target\", ...} or "
                     "{\"orbit\": {...}}" +
                         found(v));
        return false;
    }
    const size_t problems_before = problems.list().size();
    if (const json::Value* orbit = v.find("orbit")) {
        camera->kind = CameraSpec::Kind::Orbit;
        check_keys(v, at, {"orbit"}, problems);
        const std::string orbit_at = at + ".orbit";
        if (!orbit->is(json::Type::Object)) {
            problems.add(orbit_at, "expected an object {\"frames\": N, ...}" + found(*orbit));
            return false;
        }
        check_keys(*orbit, orbit_at, {"frames", "elevation_degrees", "distance_scale"}, problems);
        if (const json::Value* frames = orbit->find("frames"))
            get_integer(*frames, orbit_at + ".frames", 1, 100000, problems, &camera->orbit_frames);
        else
            problems.add(orbit_at, "missing \"frames\" (the number of frames over 360 degrees)");
        if (const json::Value* e = orbit->find("elevation_degrees")) {
            camera->orbit_elevation_given = get_number(*e, orbit_at + ".elevation_degrees", -90.0, 90.0,
                                                       "a number between -90 and 90 (exclusive)", problems,
                                                       &camera->orbit_elevation_degrees);
        }
        if (const json::Value* s = orbit->find("distance_scale"))
            get_number(*s, orbit_at + ".distance_scale", 0.0, 1e6, "a number > 0", problems,
                       &camera->orbit_distance_scale);
        return problems.list().size() == problems_before;
    }
    camera->kind = CameraSpec::Kind::LookAt;
    check_keys(v, at, {"eye", "target", "up", "fov_degrees", "near", "far"}, problems);
    const json::Value* eye = v.find("eye");
    const json::Value* target = v.find("target");
    if (!eye)
        problems.add(at, "missing \"eye\" (or use \"auto\", an index or {\"orbit\": ...})");
    else
        get_vec3(*eye, at + ".eye", problems, &camera->eye);
    if (!target)
        problems.add(at, "missing \"target\"");
    else
        get_vec3(*target, at + ".target", problems, &camera->target);
    if (const json::Value* up = v.find("up")) get_vec3(*up, at + ".up", problems, &camera->up);
    if (const json::Value* fov = v.find("fov_degrees"))
        get_number(*fov, at + ".fov_degrees", 0.0, 180.0, "a number between 0 and 180 (exclusive)", problems,
                   &camera->fov_degrees);
    if (const json::Value* n = v.find("near"))
        get_number(*n, at + ".near", 0.0, 1e30, "a number > 0", problems, &camera->znear);
    if (const json::Value* f = v.find("far"))
        get_number(*f, at + ".far", 0.0, 1e30, "a number > 0", problems, &camera->zfar);
    if (problems.list().size() != problems_before) return false;
    try {
        // The same checks the frame will make: distinct eye and target, up not along the view.
        make_look_at_view(camera->eye, camera->target, camera->up, float(camera->fov_degrees * kPi / 180.0),
                          1, 1, camera->znear, camera->zfar);
    } catch (const Error& e) {
        problems.add(at, e.what());
        return false;
    }
    return true;
}

// {scene} for a synthetic spec: characters a file name should not hold become '-'.
std::string sanitised(const std::string& text) {
    std::string out = text;
    for (char& c : out)
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
              c == '_' || c == '-'))
            c = '-';
    return out;
}

// Why files cannot be created in `dir` (missing directories below an existing one are created
// when the first frame is written), or "" when they can.
std::string directory_problem(const fs::path& dir) {
    std::error_code ec;
    fs::path probe = dir.empty() ? fs::path(".") : dir;
    while (!fs::exists(probe, ec)) {
        fs::path parent = probe.parent_path();
        probe = parent.empty() ? fs::path(".") : parent;
    }
    if (!fs::is_directory(probe, ec)) return "'" + probe.string() + "' is not a directory";
    if (access(probe.c_str(), W_OK) != 0) return "directory '" + probe.string() + "' is not writable";
    return "";
}

bool all_exist(const std::vector<std::string>& files) {
    std::error_code ec;
    for (const std::string& f : files)
        if (!fs::is_regular_file(f, ec)) return false;
    return true;
}

// Frames with the same scene and settings share one load and upload.
std::string settings_key(const RenderSettings& s) {
    std::ostringstream key;
    key << s.width << 'x' << s.height << ' ' << int(s.light) << int(s.shading) << int(s.specular)
        << int(s.filter) << ' ' << std::hexfloat << s.ambient << ' ' << s.attenuation.x << ','
        << s.attenuation.y << ',' << s.attenuation.z << ' ' << int(s.coverage) << s.general_kernels;
    key << ' ' << s.samples;
    return key.str();
}

// The loaded scene's identity: a synthetic scene depends on the viewport (quads fill it).
std::string scene_key(const RenderSpec& r) {
    if (r.synthetic.empty()) return "file:" + r.scene_path;
    return "synthetic:" + r.synthetic + "@" + std::to_string(r.settings.width) + "x" +
           std::to_string(r.settings.height);
}

double round_ms(double ms) {
    return std::round(ms * 1000.0) / 1000.0;
}

const char* status_name(FrameStatus status) {
    switch (status) {
        case FrameStatus::Ok:
            return "ok";
        case FrameStatus::Skipped:
            return "skipped";
        case FrameStatus::Failed:
            return "failed";
    }
    return "?";
}

}  // namespace

std::string CameraSpec::label() const {
    switch (kind) {
        case Kind::Auto:
            return "auto";
        case Kind::Gltf:
            return "cam" + std::to_string(gltf_index);
        case Kind::LookAt:
            return "lookat";
        case Kind::Orbit:
            return "orbit";
    }
    return "?";
}

View make_frame_view(const Scene& scene, const CameraSpec& camera, int frame, int width, int height) {
    switch (camera.kind) {
        case CameraSpec::Kind::Auto:
            return make_view(scene, kAutoCamera, width, height);
        case CameraSpec::Kind::Gltf:
            return make_view(scene, camera.gltf_index, width, height);
        case CameraSpec::Kind::LookAt:
            return make_look_at_view(camera.eye, camera.target, camera.up,
                                     float(camera.fov_degrees * kPi / 180.0), width, height, camera.znear,
                                     camera.zfar);
        case CameraSpec::Kind::Orbit:
            break;
    }
    // The turntable starts at the auto camera and turns about the vertical through its target,
    // keeping its field of view and its near and far planes (scaled with the distance).
    const View start = make_view(scene, kAutoCamera, width, height);
    glm::vec3 centre(0.0f);
    glm::vec3 lo, hi;
    if (scene.has_fixed_camera)
        centre = scene.fixed_target;
    else if (scene.bounds(lo, hi))
        centre = (lo + hi) * 0.5f;
    const glm::dvec3 offset = glm::dvec3(start.eye) - glm::dvec3(centre);
    double distance = glm::length(offset);
    if (!(distance > 0.0)) throw Error("orbit camera: the auto camera stands at its own target");
    const double elevation = camera.orbit_elevation_given
                                 ? camera.orbit_elevation_degrees * kPi / 180.0
                                 : std::asin(std::clamp(offset.y / distance, -1.0, 1.0));
    const double azimuth = std::atan2(offset.x, offset.z) + 2.0 * kPi * frame / camera.orbit_frames;
    distance *= camera.orbit_distance_scale;
    const glm::dvec3 eye = glm::dvec3(centre) +
                           distance * glm::dvec3(std::cos(elevation) * std::sin(azimuth), std::sin(elevation),
                                                 std::cos(elevation) * std::cos(azimuth));
    const float yfov = float(2.0 * std::atan(1.0 / double(start.proj[1][1])));
    return make_look_at_view(glm::vec3(eye), centre, glm::vec3(0.0f, 1.0f, 0.0f), yfov, width, height,
                             start.znear * camera.orbit_distance_scale,
                             start.zfar * camera.orbit_distance_scale);
}

JobError::JobError(std::vector<std::string> problem_list)
    : Error([&] {
          std::string all;
          for (size_t i = 0; i < problem_list.size(); ++i) all += (i ? "\n" : "") + problem_list[i];
          return all;
      }()),
      problems(std::move(problem_list)) {}

std::string expand_output_pattern(const std::string& pattern, const std::string& scene,
                                  const std::string& camera, int frame, int render) {
    std::string out;
    for (size_t i = 0; i < pattern.size(); ++i) {
        const char c = pattern[i];
        if (c == '}') {
            if (i + 1 < pattern.size() && pattern[i + 1] == '}') {
                out += '}';
                ++i;
                continue;
            }
            throw Error("stray '}' (write '}}' for a literal brace)");
        }
        if (c != '{') {
            out += c;
            continue;
        }
        if (i + 1 < pattern.size() && pattern[i + 1] == '{') {
            out += '{';
            ++i;
            continue;
        }
        const size_t close = pattern.find('}', i);
        if (close == std::string::npos) throw Error("unclosed '{' (write '{{' for a literal brace)");
        const std::string name = pattern.substr(i + 1, close - i - 1);
        if (name == "scene") {
            out += scene;
        } else if (name == "camera") {
            out += camera;
        } else if (name == "render") {
            out += std::to_string(render);
        } else if (name == "frame") {
            out += std::to_string(frame);
        } else if (name.rfind("frame:", 0) == 0) {
            const std::string width_text = name.substr(6);
            bool ok = width_text.size() >= 2 && width_text.size() <= 3 && width_text[0] == '0';
            for (size_t k = 1; ok && k < width_text.size(); ++k)
                ok = width_text[k] >= '0' && width_text[k] <= '9';
            const int width = ok ? std::stoi(width_text.substr(1)) : 0;
            if (!ok || width < 1 || width > 20)
                throw Error("'{" + name + "}': expected {frame:0N}, zero-padded to N digits (1 to 20)");
            std::string digits = std::to_string(frame);
            out += std::string(size_t(std::max(0, width - int(digits.size()))), '0') + digits;
        } else {
            throw Error("unknown placeholder '{" + name +
                        "}' (expected {scene}, {camera}, {frame}, {frame:0N} or {render})");
        }
        i = close;
    }
    return out;
}

Job load_job(const std::string& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw JobError({path + ": is a directory, not a job file"});
    std::ifstream in(path, std::ios::binary);
    if (!in) throw JobError({path + ": cannot read the job file (does it exist?)"});
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw JobError({path + ": reading failed"});
    fs::path base = fs::path(path).parent_path();
    return parse_job(text, path, base.empty() ? "." : base.string());
}

Job parse_job(const std::string& text, const std::string& path, const std::string& base_dir) {
    json::Value root;
    try {
        root = json::parse(text);
    } catch (const json::ParseError& e) {
        throw JobError({path + ":" + e.what()});
    }
    Problems problems(path);
    if (!root.is(json::Type::Object)) {
        problems.add("", std::string("expected a JSON object {\"renders\": [...]} at the top") + found(root));
        throw JobError(problems.list());
    }
    check_keys(root, "", {"description", "defaults", "renders"}, problems);
    if (const json::Value* d = root.find("description"); d && !d->is(json::Type::String))
        problems.add("description", "expected a string" + found(*d));

    SettingsSpec defaults;
    if (const json::Value* d = root.find("defaults")) {
        if (!d->is(json::Type::Object)) {
            problems.add("defaults", "expected an object" + found(*d));
        } else {
            check_keys(*d, "defaults", kSettingKeys, problems);
            apply_settings(*d, "defaults", defaults, problems);
        }
    }

    Job job;
    job.path = path;
    const json::Value* renders = root.find("renders");
    if (!renders)
        problems.add("", "missing \"renders\" (the list of renders)");
    else if (!renders->is(json::Type::Array) || renders->items().empty())
        problems.add("renders", "expected a non-empty array of renders" +
                                    (renders->is(json::Type::Array) ? std::string() : found(*renders)));
    if (!problems.empty() && (!renders || !renders->is(json::Type::Array))) throw JobError(problems.list());

    const json::Value* defaults_object = root.find("defaults");
    const bool defaults_give_output = defaults_object && defaults_object->find("output");
    std::vector<std::string> render_keys = kSettingKeys;
    render_keys.insert(render_keys.end(), {"scene", "synthetic", "camera"});
    std::map<std::string, std::pair<int, int>> writer_of;  // file -> (render, frame) writing it
    std::map<std::string, std::string> directory_checked;  // directory -> its problem ("" if none)
    const fs::path base(base_dir);
    for (size_t r = 0; renders && r < renders->items().size(); ++r) {
        const json::Value& item = renders->items()[r];
        const std::string at = "renders[" + std::to_string(r) + "]";
        if (!item.is(json::Type::Object)) {
            problems.add(at, "expected an object {\"scene\": ..., \"output\": ...}" + found(item));
            continue;
        }
        const size_t problems_before = problems.list().size();
        check_keys(item, at, render_keys, problems);
        RenderSpec spec;
        spec.index = int(r);
        SettingsSpec settings = defaults;
        apply_settings(item, at, settings, problems);
        spec.settings = settings.settings;
        spec.aovs = settings.aovs;
        spec.output_pattern = settings.output_pattern;
        if (samples_per_axis(spec.settings.samples) > 1) {
            const std::string problem =
                samples_problem(spec.settings.samples, spec.settings.width, spec.settings.height);
            if (!problem.empty()) problems.add(at + ".samples", problem);
            if (!spec.aovs.empty())
                problems.add(at + ".aov",
                             "render passes need \"samples\": 1 (they are per sample, not per pixel)");
        }

        const json::Value* scene = item.find("scene");
        const json::Value* synthetic = item.find("synthetic");
        if (scene && synthetic) {
            problems.add(at, "give either \"scene\" or \"synthetic\", not both");
        } else if (!scene && !synthetic) {
            problems.add(at, "missing \"scene\" (a glTF file) or \"synthetic\" (such as \"sphere:64\")");
        } else if (scene) {
            if (!scene->is(json::Type::String) || scene->as_string().empty()) {
                problems.add(at + ".scene", "expected the path of a .gltf or .glb file" + found(*scene));
            } else {
                fs::path p(scene->as_string());
                spec.scene_path = (p.is_absolute() ? p : base / p).lexically_normal().string();
                spec.scene_label = p.stem().string();
                std::error_code ec;
                if (!fs::exists(spec.scene_path, ec))
                    problems.add(at + ".scene", "'" + spec.scene_path + "' does not exist");
                else if (fs::is_directory(spec.scene_path, ec))
                    problems.add(at + ".scene", "'" + spec.scene_path + "' is a directory");
            }
        } else if (!synthetic->is(json::Type::String) || synthetic->as_string().empty()) {
            problems.add(at + ".synthetic",
                         "expected a spec such as \"sphere:64\" or \"quads:8\"" + found(*synthetic));
        } else {
            spec.synthetic = synthetic->as_string();
            spec.scene_label = sanitised(spec.synthetic);
        }
        if (const json::Value* camera = item.find("camera"))
            parse_camera(*camera, at + ".camera", problems, &spec.camera);
        if (!item.find("output") && !defaults_give_output)
            problems.add(at, "missing \"output\" (set it here or in \"defaults\")");
        job.renders.push_back(spec);
        if (problems.list().size() != problems_before || spec.output_pattern.empty()) continue;

        // The render's frames: expanded names, supported formats, writable directories and no
        // file written twice. One problem of each kind per render is enough to act on.
        std::vector<FrameTask> frames;
        bool directory_reported = false;
        for (int f = 0; f < spec.camera.frame_count(); ++f) {
            std::string name;
            try {
                name = expand_output_pattern(spec.output_pattern, spec.scene_label, spec.camera.label(), f,
                                             int(r));
            } catch (const Error& e) {
                problems.add(at + ".output", "'" + spec.output_pattern + "': " + e.what());
                break;
            }
            fs::path p(name);
            FrameTask task;
            task.render = int(r);
            task.frame = f;
            task.output = (p.is_absolute() ? p : base / p).lexically_normal().string();
            try {
                encoding_for_path(task.output);
            } catch (const Error& e) {
                problems.add(at + ".output", e.what());
                break;
            }
            std::error_code ec;
            if (fs::path(task.output).filename().empty() || fs::is_directory(task.output, ec)) {
                problems.add(at + ".output", "'" + task.output + "' is a directory, not an image file name");
                break;
            }
            task.files = frame_output_files(task.output, spec.aovs);
            bool collided = false;
            for (const std::string& file : task.files) {
                auto [previous, inserted] = writer_of.emplace(file, std::make_pair(int(r), f));
                if (inserted) continue;
                const auto [other_render, other_frame] = previous->second;
                problems.add(
                    at + ".output",
                    "'" + file + "' would be written by " +
                        (other_render == int(r) ? "frames " + std::to_string(other_frame) + " and " +
                                                      std::to_string(f) + " (add {frame} to the pattern)"
                                                : "renders[" + std::to_string(other_render) + "] frame " +
                                                      std::to_string(other_frame) + " too"));
                collided = true;
                break;
            }
            if (collided) break;
            const std::string dir = fs::path(task.output).parent_path().string();
            auto checked = directory_checked.find(dir);
            if (checked == directory_checked.end())
                checked = directory_checked.emplace(dir, directory_problem(dir)).first;
            if (!checked->second.empty() && !directory_reported) {
                problems.add(at + ".output", "'" + task.output + "': " + checked->second);
                directory_reported = true;
            }
            frames.push_back(std::move(task));
        }
        job.frames.insert(job.frames.end(), frames.begin(), frames.end());
    }
    if (!problems.empty()) throw JobError(problems.list());
    return job;
}

Shard parse_shard(const std::string& text) {
    const size_t slash = text.find('/');
    Shard shard;
    bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size() &&
              text.find_first_not_of("0123456789/") == std::string::npos &&
              text.find('/', slash + 1) == std::string::npos && slash <= 9 && text.size() - slash - 1 <= 9;
    if (ok) {
        shard.index = std::stoi(text.substr(0, slash));
        shard.count = std::stoi(text.substr(slash + 1));
        ok = shard.count >= 1 && shard.index >= 1 && shard.index <= shard.count;
    }
    if (!ok) throw Error("--shard '" + text + "': expected I/N with 1 <= I <= N, such as 2/4");
    return shard;
}

std::pair<size_t, size_t> shard_range(size_t total, Shard shard) {
    const size_t n = size_t(shard.count), i = size_t(shard.index - 1);
    return {total * i / n, total * (i + 1) / n};
}

RunSummary run_job(const Job& job, const RunOptions& options, Observer& observer) {
    const auto run_start = Clock::now();
    RunSummary summary;
    summary.shard = options.shard;
    summary.order = options.order;
    const std::vector<size_t> shard = shard_frames(job.frames.size(), options.shard, options.order);
    summary.first_frame = shard.empty() ? 0 : shard.front();
    summary.last_frame = shard.empty() ? 0 : shard.back() + 1;
    const DeviceInfo device = select_device(options.device);
    summary.device = device.label();

    // --resume: frames whose files are all there are done already.
    std::vector<size_t> to_render;
    for (size_t i : shard) {
        FrameResult r;
        r.job_frame = i;
        if (options.resume && all_exist(job.frames[i].files))
            r.status = FrameStatus::Skipped;
        else
            to_render.push_back(i);
        summary.results.push_back(r);
    }
    observer.started(summary.results.size(), to_render.size());
    for (const FrameResult& r : summary.results)
        if (r.status == FrameStatus::Skipped) {
            ++summary.skipped;
            observer.frame_done(r);
        }

    // Groups of frames sharing a scene and settings, in order of first appearance; groups of the
    // same scene next to each other, so each scene is loaded from disk once.
    struct Group {
        std::string scene, settings;
        std::vector<size_t> frames;
    };
    std::vector<Group> groups;
    for (size_t i : to_render) {
        const RenderSpec& spec = job.renders[size_t(job.frames[i].render)];
        const std::string scene = scene_key(spec), settings = settings_key(spec.settings);
        auto g = std::find_if(groups.begin(), groups.end(),
                              [&](const Group& x) { return x.scene == scene && x.settings == settings; });
        if (g == groups.end()) {
            groups.push_back({scene, settings, {}});
            g = groups.end() - 1;
        }
        g->frames.push_back(i);
    }
    std::vector<std::string> scene_order;
    for (const Group& g : groups)
        if (std::find(scene_order.begin(), scene_order.end(), g.scene) == scene_order.end())
            scene_order.push_back(g.scene);
    std::stable_sort(groups.begin(), groups.end(), [&](const Group& a, const Group& b) {
        return std::find(scene_order.begin(), scene_order.end(), a.scene) <
               std::find(scene_order.begin(), scene_order.end(), b.scene);
    });

    std::optional<Renderer> renderer;
    if (!groups.empty()) renderer.emplace(device);
    std::string loaded_scene, scene_error;
    Scene scene;
    for (const Group& group : groups) {
        const RenderSpec& first = job.renders[size_t(job.frames[group.frames.front()].render)];
        SceneLoad load;
        load.scene = first.scene_name();
        load.width = first.settings.width;
        load.height = first.settings.height;
        load.frames = group.frames.size();
        if (group.scene != loaded_scene) {
            loaded_scene = group.scene;
            scene = Scene{};
            scene_error.clear();
            const auto start = Clock::now();
            try {
                scene = first.synthetic.empty() ? load_gltf(first.scene_path)
                                                : make_synthetic_scene(first.synthetic, first.settings.width,
                                                                       first.settings.height);
                for (const std::string& w : scene.warnings) observer.message("warning: " + w);
            } catch (const std::exception& e) {
                scene_error = e.what();
            }
            load.load_ms = ms_since(start);
        }
        std::string error = scene_error;
        std::optional<SceneAovTables> tables;
        if (error.empty()) {
            try {
                renderer->load(scene, first.settings);
                load.upload_ms = renderer->upload_ms();
                load.compile_ms = renderer->compile_ms();
                load.program_from_cache = renderer->program_from_cache();
                tables.emplace(scene);
            } catch (const cl::Error& e) {
                error = load.scene + ": " + describe_cl_error(e, device);
            } catch (const std::exception& e) {
                error = e.what();
            }
        }
        load.error = error;
        summary.scene_loads.push_back(load);

        for (size_t i : group.frames) {
            // results are in ascending job order, one per frame of the shard
            FrameResult& r = *std::lower_bound(
                summary.results.begin(), summary.results.end(), i,
                [](const FrameResult& result, size_t job_frame) { return result.job_frame < job_frame; });
            const FrameTask& task = job.frames[i];
            const RenderSpec& spec = job.renders[size_t(task.render)];
            const auto start = Clock::now();
            try {
                if (!error.empty()) throw Error(error);
                const View view = make_frame_view(scene, spec.camera, task.frame, spec.settings.width,
                                                  spec.settings.height);
                r.times = renderer->render(view);
                const fs::path dir = fs::path(task.output).parent_path();
                std::error_code ec;
                if (!dir.empty()) fs::create_directories(dir, ec);
                if (ec)
                    throw Error(task.output + ": cannot create directory '" + dir.string() +
                                "': " + ec.message());
                const OutputTimes out = write_frame_outputs(*renderer, view, *tables, spec.aovs, task.output);
                r.readback_ms = out.readback_ms;
                r.write_ms = out.write_ms;
                r.status = FrameStatus::Ok;
                ++summary.rendered;
            } catch (const cl::Error& e) {
                r.status = FrameStatus::Failed;
                r.error = describe_cl_error(e, device);
            } catch (const std::exception& e) {
                r.status = FrameStatus::Failed;
                r.error = e.what();
            }
            if (r.status == FrameStatus::Failed) ++summary.failed;
            r.total_ms = ms_since(start);
            observer.frame_done(r);
        }
    }
    summary.total_ms = ms_since(run_start);
    return summary;
}

json::Value make_report(const Job& job, const RunSummary& summary) {
    using json::Value;
    Value report = Value::object();
    report.set("job", Value::string(job.path));
    report.set("device", Value::string(summary.device));
    report.set("shard", Value::string(std::to_string(summary.shard.index) + "/" +
                                      std::to_string(summary.shard.count)));
    report.set("shard_order", Value::string(shard_order_name(summary.order)));
    report.set("job_frames", Value::number(double(job.frames.size())));
    report.set("shard_frames", Value::number(double(summary.results.size())));
    report.set("rendered", Value::number(double(summary.rendered)));
    report.set("skipped", Value::number(double(summary.skipped)));
    report.set("failed", Value::number(double(summary.failed)));
    report.set("total_ms", Value::number(round_ms(summary.total_ms)));
    const double seconds = summary.total_ms / 1000.0;
    report.set("fps",
               Value::number(seconds > 0.0 ? std::round(summary.rendered / seconds * 1000.0) / 1000.0 : 0.0));

    Value loads = Value::array();
    for (const SceneLoad& l : summary.scene_loads) {
        Value entry = Value::object();
        entry.set("scene", Value::string(l.scene));
        entry.set("width", Value::number(l.width));
        entry.set("height", Value::number(l.height));
        entry.set("frames", Value::number(double(l.frames)));
        entry.set("load_ms", Value::number(round_ms(l.load_ms)));
        entry.set("compile_ms", Value::number(round_ms(l.compile_ms)));
        entry.set("program_from_cache", Value::boolean(l.program_from_cache));
        entry.set("upload_ms", Value::number(round_ms(l.upload_ms)));
        if (!l.error.empty()) entry.set("error", Value::string(l.error));
        loads.push_back(std::move(entry));
    }
    report.set("scene_loads", std::move(loads));

    Value frames = Value::array();
    for (const FrameResult& r : summary.results) {
        const FrameTask& task = job.frames[r.job_frame];
        const RenderSpec& spec = job.renders[size_t(task.render)];
        Value entry = Value::object();
        entry.set("index", Value::number(double(r.job_frame)));
        entry.set("render", Value::number(task.render));
        entry.set("scene", Value::string(spec.scene_name()));
        entry.set("camera", Value::string(spec.camera.label()));
        entry.set("frame", Value::number(task.frame));
        entry.set("output", Value::string(task.output));
        Value files = Value::array();
        for (const std::string& f : task.files) files.push_back(Value::string(f));
        entry.set("files", std::move(files));
        entry.set("status", Value::string(status_name(r.status)));
        if (r.status == FrameStatus::Failed) entry.set("error", Value::string(r.error));
        Value stages = Value::object();
        for (const StageTime& s : r.times.stages) stages.set(s.stage, Value::number(round_ms(s.ms)));
        entry.set("stages", std::move(stages));
        entry.set("frame_ms", Value::number(round_ms(r.times.frame_ms)));
        entry.set("readback_ms", Value::number(round_ms(r.readback_ms)));
        entry.set("write_ms", Value::number(round_ms(r.write_ms)));
        entry.set("total_ms", Value::number(round_ms(r.total_ms)));
        frames.push_back(std::move(entry));
    }
    report.set("frames", std::move(frames));
    return report;
}

}  // namespace clr::batch
