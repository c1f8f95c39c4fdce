// job_file.cpp: a job file's JSON -> validated renders and frames. Every problem is collected,
// each naming the file, the line and column of the value and the key path, before anything runs.
#include "batch/job_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "batch/output_pattern.h"
#include "common/json_reader.h"
#include "output/image_output.h"
#include "scene/gltf_loader.h"

namespace clr::batch {

namespace fs = std::filesystem;

namespace {

using json::Json;

constexpr double kPi = 3.14159265358979323846;

// A value of the job: as messages name it ("renders[0].width") and as the document locates it
// (the JSON pointer "/renders/0/width").
struct Where {
    std::string path, pointer;
    Where member(const std::string& key) const {
        return {path.empty() ? key : path + "." + key, json::child_pointer(pointer, key)};
    }
    Where item(size_t index) const {
        return {path + "[" + std::to_string(index) + "]", json::child_pointer(pointer, index)};
    }
};

// The problems of one job file, each "JOB:LINE:COL: where: what".
class Problems {
  public:
    Problems(std::string job, const json::Document& document) : job_(std::move(job)), document_(document) {}
    // At the value `at` (the key too, for a member that is not known).
    // At the value `at`, or the nearest enclosing value the document has (a setting a render
    // inherits is not in its object).
    void add(const Where& at, const std::string& what) {
        std::string pointer = at.pointer;
        json::Position p = document_.value_position(pointer);
        while (p.line == 0 && !pointer.empty()) {
            pointer.erase(pointer.rfind('/'));
            p = document_.value_position(pointer);
        }
        add(at, what, p);
    }
    void add_at_key(const Where& at, const std::string& what) {
        add(at, what, document_.key_position(at.pointer));
    }
    // At a member of `at`'s object: its name is in the path, the position is the member's key.
    void add_member(const Where& object, const std::string& key, const std::string& what) {
        const Where at = object.member(key);
        add({object.path, at.pointer}, what, document_.key_position(at.pointer));
    }
    bool empty() const { return list_.empty(); }
    size_t count() const { return list_.size(); }
    const std::vector<std::string>& list() const { return list_; }

  private:
    void add(const Where& at, const std::string& what, json::Position p) {
        const std::string position =
            p.line > 0 ? ":" + std::to_string(p.line) + ":" + std::to_string(p.column) : "";
        list_.push_back(job_ + position + ": " + (at.path.empty() ? "" : at.path + ": ") + what);
    }
    std::string job_;
    const json::Document& document_;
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
std::string found(const Json& v) {
    if (v.is_number()) return ", found " + number_text(v.get<double>());
    if (v.is_string()) return ", found '" + v.get<std::string>() + "'";
    return std::string(", found ") + json::describe(v);
}

void check_keys(const Json& object, const Where& where, const std::vector<std::string>& known,
                Problems& problems) {
    for (const auto& [key, value] : object.items()) {
        if (std::find(known.begin(), known.end(), key) != known.end()) continue;
        std::string closest;
        size_t closest_distance = 3;  // suggest only near misses
        for (const std::string& k : known) {
            size_t d = edit_distance(key, k);
            if (d < closest_distance) {
                closest_distance = d;
                closest = k;
            }
        }
        problems.add_member(
            where, key,
            "unknown key '" + key + "'" + (closest.empty() ? "" : " (did you mean '" + closest + "'?)"));
    }
}

bool is_integer(const Json& v) {
    return v.is_number_integer() || (v.is_number_float() && v.get<double>() == std::floor(v.get<double>()));
}

bool get_integer(const Json& v, const Where& where, long lo, long hi, Problems& problems, int* out) {
    const bool ok = is_integer(v) && v.get<double>() >= double(lo) && v.get<double>() <= double(hi);
    if (!ok) {
        problems.add(
            where, "expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + found(v));
        return false;
    }
    *out = int(v.get<double>());
    return true;
}

// A finite number in (lo, hi) (open ends: the camera limits are exclusive).
bool get_number(const Json& v, const Where& where, double lo, double hi, const std::string& range_text,
                Problems& problems, float* out) {
    const bool ok =
        v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() > lo && v.get<double>() < hi;
    if (!ok) {
        problems.add(where, "expected " + range_text + found(v));
        return false;
    }
    *out = float(v.get<double>());
    return true;
}

bool get_vec3(const Json& v, const Where& where, Problems& problems, glm::vec3* out) {
    bool ok = v.is_array() && v.size() == 3;
    for (size_t i = 0; ok && i < 3; ++i) ok = v[i].is_number() && std::isfinite(float(v[i].get<double>()));
    if (!ok) {
        problems.add(where,
                     "expected an array of 3 numbers [x, y, z]" + (v.is_array() ? std::string() : found(v)));
        return false;
    }
    for (int i = 0; i < 3; ++i) (*out)[i] = float(v[size_t(i)].get<double>());
    return true;
}

// A number in the form the command line would be given it: the job's own digits, so that
// "ambient": 0.1 reads as --ambient 0.1 does.
std::string number_as_text(const Json& v) {
    if (v.is_number_integer()) return v.dump();
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.17g", v.get<double>());
    return buffer;
}

// The command-line text of a render option's JSON value ("phong", 32, [1, 0, 0], true), or false
// when the value has the wrong JSON type.
bool option_text(const SettingOption& option, const Json& v, std::string* text) {
    switch (option.kind) {
        case SettingOption::Kind::Word:
            if (v.is_boolean() && option.words == std::vector<std::string>{"on", "off"}) {
                *text = v.get<bool>() ? "on" : "off";
                return true;
            }
            if (!v.is_string()) return false;
            *text = v.get<std::string>();
            return true;
        case SettingOption::Kind::Integer:
            if (!is_integer(v)) return false;
            *text = number_as_text(v);
            return true;
        case SettingOption::Kind::Number:
            if (!v.is_number()) return false;
            *text = number_as_text(v);
            return true;
        case SettingOption::Kind::Triple:
            if (!v.is_array() || v.size() != 3) return false;
            text->clear();
            for (const Json& k : v) {
                if (!k.is_number()) return false;
                *text += (text->empty() ? "" : ",") + number_as_text(k);
            }
            return true;
    }
    return false;
}

void apply_option(const SettingOption& option, const Json& v, const Where& at, RenderSettings& settings,
                  Problems& problems) {
    std::string text, problem;
    RenderSettings scratch;
    if (!option_text(option, v, &text))
        problem = option.kind == SettingOption::Kind::Triple ? "expected [KC, KL, KQ], three numbers >= 0"
                                                             : option.parse("", scratch);
    else
        problem = option.parse(text, settings);
    if (!problem.empty()) problems.add(at, problem + found(v));
}

// What a render inherits from "defaults" and may set itself.
struct SettingsSpec {
    RenderSettings settings;
    std::vector<AovPass> aovs;
    std::string output_pattern;
    ImageWriteOptions image_options;
};

std::vector<std::string> setting_keys() {
    std::vector<std::string> keys;
    for (const SettingOption& o : setting_options()) keys.push_back(o.name);
    keys.insert(keys.end(), {"aov", "output", "png_compression", "exr_compression"});
    return keys;
}

void apply_aov(const Json& v, const Where& at, SettingsSpec& spec, Problems& problems) {
    std::string list;
    bool ok = v.is_string();
    if (ok) list = v.get<std::string>();
    if (v.is_array()) {
        ok = !v.empty();
        for (const Json& item : v) {
            ok = ok && item.is_string();
            if (ok) list += (list.empty() ? "" : ",") + item.get<std::string>();
        }
    }
    if (!ok) {
        problems.add(at, "expected a list of passes, \"depth,normal\" or [\"depth\", \"normal\"]" + found(v));
        return;
    }
    try {
        spec.aovs = parse_aov_list(list);
    } catch (const Error& e) {
        problems.add(at, e.what());
    }
}

void apply_settings(const Json& object, const Where& where, SettingsSpec& spec, Problems& problems) {
    for (const auto& [key, v] : object.items()) {
        const Where at = where.member(key);
        if (const SettingOption* option = find_setting_option(key)) {
            apply_option(*option, v, at, spec.settings, problems);
        } else if (key == "aov") {
            apply_aov(v, at, spec, problems);
        } else if (key == "png_compression") {
            get_integer(v, at, 0, 9, problems, &spec.image_options.png_compression);
        } else if (key == "exr_compression") {
            const std::vector<std::string>& names = exr_compressions();
            if (!v.is_string() || std::find(names.begin(), names.end(), v.get<std::string>()) == names.end())
                problems.add(at, "expected " + allowed_words(names) + found(v));
            else
                spec.image_options.exr_compression = v.get<std::string>();
        } else if (key == "output") {
            if (!v.is_string() || v.get<std::string>().empty())
                problems.add(
                    at, "expected a file name pattern such as \"frames/{scene}_{frame:04}.png\"" + found(v));
            else
                spec.output_pattern = v.get<std::string>();
        }
    }
}

bool parse_orbit(const Json& v, const Where& at, Problems& problems, CameraSpec* camera) {
    camera->kind = CameraSpec::Kind::Orbit;
    check_keys(v, at, {"orbit"}, problems);
    const Where orbit_at = at.member("orbit");
    const Json& orbit = v.at("orbit");
    if (!orbit.is_object()) {
        problems.add(orbit_at, "expected an object {\"frames\": N, ...}" + found(orbit));
        return false;
    }
    check_keys(orbit, orbit_at, {"frames", "elevation_degrees", "distance_scale"}, problems);
    if (orbit.contains("frames"))
        get_integer(orbit["frames"], orbit_at.member("frames"), 1, 100000, problems, &camera->orbit_frames);
    else
        problems.add(orbit_at, "missing \"frames\" (the number of frames over 360 degrees)");
    if (orbit.contains("elevation_degrees"))
        camera->orbit_elevation_given =
            get_number(orbit["elevation_degrees"], orbit_at.member("elevation_degrees"), -90.0, 90.0,
                       "a number between -90 and 90 (exclusive)", problems, &camera->orbit_elevation_degrees);
    if (orbit.contains("distance_scale"))
        get_number(orbit["distance_scale"], orbit_at.member("distance_scale"), 0.0, 1e6, "a number > 0",
                   problems, &camera->orbit_distance_scale);
    return true;
}

void parse_look_at(const Json& v, const Where& at, Problems& problems, CameraSpec* camera) {
    camera->kind = CameraSpec::Kind::LookAt;
    check_keys(v, at, {"eye", "target", "up", "fov_degrees", "near", "far"}, problems);
    if (!v.contains("eye"))
        problems.add(at, "missing \"eye\" (or use \"auto\", an index or {\"orbit\": ...})");
    else
        get_vec3(v["eye"], at.member("eye"), problems, &camera->eye);
    if (!v.contains("target"))
        problems.add(at, "missing \"target\"");
    else
        get_vec3(v["target"], at.member("target"), problems, &camera->target);
    if (v.contains("up")) get_vec3(v["up"], at.member("up"), problems, &camera->up);
    if (v.contains("fov_degrees"))
        get_number(v["fov_degrees"], at.member("fov_degrees"), 0.0, 180.0,
                   "a number between 0 and 180 (exclusive)", problems, &camera->fov_degrees);
    if (v.contains("near"))
        get_number(v["near"], at.member("near"), 0.0, 1e30, "a number > 0", problems, &camera->znear);
    if (v.contains("far"))
        get_number(v["far"], at.member("far"), 0.0, 1e30, "a number > 0", problems, &camera->zfar);
}

void parse_camera(const Json& v, const Where& at, Problems& problems, CameraSpec* camera) {
    if (v.is_string() && v.get<std::string>() == "auto") {
        camera->kind = CameraSpec::Kind::Auto;
        return;
    }
    if (v.is_number()) {
        camera->kind = CameraSpec::Kind::Gltf;
        get_integer(v, at, 0, 1 << 30, problems, &camera->gltf_index);
        return;
    }
    if (!v.is_object()) {
        problems.add(at,
                     "expected \"auto\", a glTF camera index, a look-at object {\"eye\", \"target\", ...} or "
                     "{\"orbit\": {...}}" +
                         found(v));
        return;
    }
    if (v.contains("orbit")) {
        parse_orbit(v, at, problems, camera);
        return;
    }
    const size_t problems_before = problems.count();
    parse_look_at(v, at, problems, camera);
    if (problems.count() != problems_before) return;
    try {
        // The same checks the frame will make: distinct eye and target, up not along the view.
        make_look_at_view(camera->eye, camera->target, camera->up, float(camera->fov_degrees * kPi / 180.0),
                          1, 1, camera->znear, camera->zfar);
    } catch (const Error& e) {
        problems.add(at, e.what());
    }
}

// "scene" (a file, resolved against the job's directory) or "synthetic".
void parse_scene(const Json& item, const Where& at, const fs::path& base, Problems& problems,
                 RenderSpec& spec) {
    const bool has_scene = item.contains("scene"), has_synthetic = item.contains("synthetic");
    if (has_scene && has_synthetic) {
        problems.add(at, "give either \"scene\" or \"synthetic\", not both");
    } else if (!has_scene && !has_synthetic) {
        problems.add(at, "missing \"scene\" (a glTF file) or \"synthetic\" (such as \"sphere:64\")");
    } else if (has_scene) {
        const Json& scene = item["scene"];
        if (!scene.is_string() || scene.get<std::string>().empty()) {
            problems.add(at.member("scene"), "expected the path of a .gltf or .glb file" + found(scene));
            return;
        }
        fs::path p(scene.get<std::string>());
        spec.scene_path = (p.is_absolute() ? p : base / p).lexically_normal().string();
        spec.scene_label = p.stem().string();
        std::error_code ec;
        if (!fs::exists(spec.scene_path, ec))
            problems.add(at.member("scene"), "'" + spec.scene_path + "' does not exist");
        else if (fs::is_directory(spec.scene_path, ec))
            problems.add(at.member("scene"), "'" + spec.scene_path + "' is a directory");
    } else {
        const Json& synthetic = item["synthetic"];
        if (!synthetic.is_string() || synthetic.get<std::string>().empty()) {
            problems.add(at.member("synthetic"),
                         "expected a spec such as \"sphere:64\" or \"quads:8\"" + found(synthetic));
            return;
        }
        spec.synthetic = synthetic.get<std::string>();
        spec.scene_label = file_name_safe(spec.synthetic);
    }
}

// The animations of the job's scenes, each file read once while the job is checked.
using AnimationTable = std::map<std::string, std::vector<Animation>>;

const std::vector<Animation>* scene_animations(const RenderSpec& spec, const Where& scene_at,
                                               Problems& problems, AnimationTable& table) {
    auto known = table.find(spec.scene_path);
    if (known != table.end()) return &known->second;
    try {
        Scene scene = load_gltf(spec.scene_path);
        for (Animation& a : scene.animations) {
            a.samplers.clear();  // only names and key ranges are needed here
            a.channels.clear();
        }
        return &table.emplace(spec.scene_path, std::move(scene.animations)).first->second;
    } catch (const Error& e) {
        problems.add(scene_at, e.what());
        return nullptr;
    }
}

// "animation": {"index": N | "name": S, "fps": F, "start": S0, "end": S1 | "frames": K}.
void parse_animation(const Json& v, const Where& at, const Where& scene_at, Problems& problems,
                     AnimationTable& table, RenderSpec& spec) {
    if (!v.is_object()) {
        problems.add(at, "expected an object {\"index\": N or \"name\": S, \"fps\": F, ...}" + found(v));
        return;
    }
    const size_t problems_before = problems.count();
    check_keys(v, at, {"index", "name", "fps", "start", "end", "frames"}, problems);
    AnimationSpec& a = spec.animation;
    a.enabled = true;
    if (v.contains("index") && v.contains("name"))
        problems.add(at, "give either \"index\" or \"name\", not both");
    if (v.contains("index")) get_integer(v["index"], at.member("index"), 0, 1 << 30, problems, &a.index);
    if (v.contains("name")) {
        if (!v["name"].is_string() || v["name"].get<std::string>().empty())
            problems.add(at.member("name"), "expected the animation's name" + found(v["name"]));
        else
            a.name = v["name"].get<std::string>();
    }
    float fps = 0.0f;
    if (!v.contains("fps"))
        problems.add(at, "missing \"fps\" (frames per second of animation time)");
    else
        get_number(v["fps"], at.member("fps"), 0.0, 10000.0, "frames per second, a number > 0", problems,
                   &fps);
    a.fps = fps;
    float start = 0.0f, end = 0.0f;
    const bool has_start = v.contains("start"), has_end = v.contains("end"),
               has_frames = v.contains("frames");
    if (has_start)
        get_number(v["start"], at.member("start"), -1e30, 1e30, "a time in seconds", problems, &start);
    if (has_end) get_number(v["end"], at.member("end"), -1e30, 1e30, "a time in seconds", problems, &end);
    if (has_end && has_frames) problems.add(at, "give either \"end\" or \"frames\", not both");
    if (has_frames) get_integer(v["frames"], at.member("frames"), 1, 1000000, problems, &a.frames);
    if (!spec.synthetic.empty()) {
        problems.add(at, "a synthetic scene has no animations");
        return;
    }
    if (problems.count() != problems_before || spec.scene_path.empty()) return;
    const std::vector<Animation>* animations = scene_animations(spec, scene_at, problems, table);
    if (!animations) return;
    const std::string file = fs::path(spec.scene_path).filename().string();
    if (animations->empty()) {
        problems.add(at, "'" + file + "' has no animations");
        return;
    }
    if (!a.name.empty()) {
        const auto named = std::find_if(animations->begin(), animations->end(),
                                        [&](const Animation& x) { return x.name == a.name; });
        if (named == animations->end()) {
            std::string names;
            for (const Animation& x : *animations)
                if (!x.name.empty()) names += (names.empty() ? "" : ", ") + ("'" + x.name + "'");
            problems.add(at.member("name"),
                         "'" + file + "' has no animation named '" + a.name + "'" +
                             (names.empty() ? std::string(" (its animations have no names)")
                                            : " (it has " + names + ")"));
            return;
        }
        a.index = int(named - animations->begin());
    } else if (!v.contains("index") && animations->size() > 1) {
        problems.add(at, "'" + file + "' has " + std::to_string(animations->size()) +
                             " animations: choose one with \"index\" or \"name\"");
        return;
    } else if (size_t(a.index) >= animations->size()) {
        problems.add(at.member("index"), "'" + file + "' has " + std::to_string(animations->size()) +
                                             (animations->size() == 1 ? " animation" : " animations") +
                                             ", so the index must be below that");
        return;
    }
    const Animation& animation = (*animations)[size_t(a.index)];
    a.start = has_start ? double(start) : double(animation.start);
    if (has_frames) return;
    const double last = has_end ? double(end) : double(animation.end);
    if (last < a.start) {
        problems.add(
            has_end ? at.member("end") : at,
            "the end " + format_time(last) + " s is before the start " + format_time(a.start) + " s");
        return;
    }
    // Every frame from the start to the end, the end included when it falls on a frame (a small
    // tolerance absorbs the rounding of durations written in decimal).
    const double count = std::floor((last - a.start) * a.fps + 1e-6) + 1.0;
    if (count > 1000000.0) {
        problems.add(at, format_time(last - a.start) + " s at " + number_text(a.fps) +
                             " fps is more than 1000000 frames");
        return;
    }
    a.frames = int(count);
}

// What the whole job's frames share while their files are checked.
struct OutputChecks {
    fs::path base;
    std::map<std::string, std::pair<int, int>> writer_of;  // file -> (render, frame) writing it
    std::map<std::string, std::string> directory_checked;  // directory -> its problem ("" if none)
};

// The render's frames: expanded names, supported formats, writable directories and no file
// written twice. One problem of each kind per render is enough to act on.
std::vector<FrameTask> expand_frames(const RenderSpec& spec, const Where& output_at, OutputChecks& checks,
                                     Problems& problems) {
    const int r = spec.index;
    std::vector<FrameTask> frames;
    bool directory_reported = false;
    for (int f = 0; f < render_frame_count(spec); ++f) {
        std::string name;
        const double time = spec.animation.enabled ? spec.animation.time_of(f) : 0.0;
        try {
            name = expand_output_pattern(spec.output_pattern, spec.scene_label, spec.camera.label(), f, r,
                                         spec.animation.enabled ? format_time(time) : std::string());
        } catch (const Error& e) {
            problems.add(output_at, "'" + spec.output_pattern + "': " + e.what());
            break;
        }
        fs::path p(name);
        FrameTask task;
        task.render = r;
        task.frame = f;
        task.animated = spec.animation.enabled;
        task.time = time;
        task.output = (p.is_absolute() ? p : checks.base / p).lexically_normal().string();
        try {
            encoding_for_path(task.output);
        } catch (const Error& e) {
            problems.add(output_at, e.what());
            break;
        }
        std::error_code ec;
        if (fs::path(task.output).filename().empty() || fs::is_directory(task.output, ec)) {
            problems.add(output_at, "'" + task.output + "' is a directory, not an image file name");
            break;
        }
        task.files = frame_output_files(task.output, spec.aovs);
        bool collided = false;
        for (const std::string& file : task.files) {
            auto [previous, inserted] = checks.writer_of.emplace(file, std::make_pair(r, f));
            if (inserted) continue;
            const auto [other_render, other_frame] = previous->second;
            problems.add(output_at,
                         "'" + file + "' would be written by " +
                             (other_render == r ? "frames " + std::to_string(other_frame) + " and " +
                                                      std::to_string(f) + " (add {frame} to the pattern)"
                                                : "renders[" + std::to_string(other_render) + "] frame " +
                                                      std::to_string(other_frame) + " too"));
            collided = true;
            break;
        }
        if (collided) break;
        const std::string dir = fs::path(task.output).parent_path().string();
        auto checked = checks.directory_checked.find(dir);
        if (checked == checks.directory_checked.end())
            checked = checks.directory_checked.emplace(dir, directory_problem(dir)).first;
        if (!checked->second.empty() && !directory_reported) {
            problems.add(output_at, "'" + task.output + "': " + checked->second);
            directory_reported = true;
        }
        frames.push_back(std::move(task));
    }
    return frames;
}

// One entry of "renders": its settings over the defaults, its scene and camera, and the checks
// that need all of them. Returns false when it has problems (its frames are then not expanded).
bool parse_render(const Json& item, const Where& at, const SettingsSpec& defaults, bool defaults_give_output,
                  const fs::path& base, Problems& problems, AnimationTable& animations, RenderSpec& spec) {
    const size_t problems_before = problems.count();
    std::vector<std::string> render_keys = setting_keys();
    render_keys.insert(render_keys.end(), {"scene", "synthetic", "camera", "animation"});
    check_keys(item, at, render_keys, problems);
    SettingsSpec settings = defaults;
    apply_settings(item, at, settings, problems);
    spec.settings = settings.settings;
    spec.aovs = settings.aovs;
    spec.output_pattern = settings.output_pattern;
    spec.image_options = settings.image_options;
    const Where samples_at = item.contains("samples") ? at.member("samples") : at;
    const auto [option, problem] = settings_problem(spec.settings);
    if (!option.empty()) problems.add({at.member(option).path, samples_at.pointer}, problem);
    if (samples_per_axis(spec.settings.samples) > 1 && !spec.aovs.empty())
        problems.add(item.contains("aov") ? at.member("aov") : Where{at.member("aov").path, at.pointer},
                     "render passes need \"samples\": 1 (they are per sample, not per pixel)");
    parse_scene(item, at, base, problems, spec);
    if (item.contains("camera")) parse_camera(item["camera"], at.member("camera"), problems, &spec.camera);
    if (item.contains("animation") && problems.count() == problems_before)
        parse_animation(item["animation"], at.member("animation"), at.member("scene"), problems, animations,
                        spec);
    if (!item.contains("output") && !defaults_give_output)
        problems.add(at, "missing \"output\" (set it here or in \"defaults\")");
    return problems.count() == problems_before && !spec.output_pattern.empty();
}

json::Document parse_document(const std::string& text, const std::string& path) {
    try {
        return json::parse_with_positions(text);
    } catch (const json::ParseError& e) {
        throw JobError({path + ":" + e.what()});
    }
}

}  // namespace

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
    const json::Document document = parse_document(text, path);
    const Json& root = document.root;
    Problems problems(path, document);
    const Where top;
    if (!root.is_object()) {
        problems.add(top,
                     std::string("expected a JSON object {\"renders\": [...]} at the top") + found(root));
        throw JobError(problems.list());
    }
    check_keys(root, top, {"description", "defaults", "renders"}, problems);
    if (root.contains("description") && !root["description"].is_string())
        problems.add(top.member("description"), "expected a string" + found(root["description"]));

    SettingsSpec defaults;
    const bool has_defaults = root.contains("defaults");
    if (has_defaults) {
        const Json& d = root["defaults"];
        if (!d.is_object()) {
            problems.add(top.member("defaults"), "expected an object" + found(d));
        } else {
            check_keys(d, top.member("defaults"), setting_keys(), problems);
            apply_settings(d, top.member("defaults"), defaults, problems);
        }
    }
    const bool defaults_give_output =
        has_defaults && root["defaults"].is_object() && root["defaults"].contains("output");

    Job job;
    job.path = path;
    const bool has_renders = root.contains("renders");
    const Json* renders = has_renders ? &root["renders"] : nullptr;
    if (!renders)
        problems.add(top, "missing \"renders\" (the list of renders)");
    else if (!renders->is_array() || renders->empty())
        problems.add(top.member("renders"), "expected a non-empty array of renders" +
                                                (renders->is_array() ? std::string() : found(*renders)));
    if (!problems.empty() && (!renders || !renders->is_array())) throw JobError(problems.list());

    OutputChecks checks;
    checks.base = fs::path(base_dir);
    AnimationTable animations;
    for (size_t r = 0; renders && r < renders->size(); ++r) {
        const Json& item = (*renders)[r];
        const Where at = top.member("renders").item(r);
        if (!item.is_object()) {
            problems.add(at, "expected an object {\"scene\": ..., \"output\": ...}" + found(item));
            continue;
        }
        RenderSpec spec;
        spec.index = int(r);
        const bool ok =
            parse_render(item, at, defaults, defaults_give_output, checks.base, problems, animations, spec);
        job.renders.push_back(spec);
        if (!ok) continue;
        // The output pattern is where it was set: the render's own or the defaults'.
        const Where output_at = {at.member("output").path,
                                 item.contains("output") ? at.member("output").pointer
                                                         : top.member("defaults").member("output").pointer};
        const std::vector<FrameTask> frames = expand_frames(job.renders.back(), output_at, checks, problems);
        job.frames.insert(job.frames.end(), frames.begin(), frames.end());
    }
    if (!problems.empty()) throw JobError(problems.list());
    return job;
}

}  // namespace clr::batch
