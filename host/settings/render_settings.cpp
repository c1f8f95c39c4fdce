// render_settings.cpp: the option table, the word tables and the kernel codes of the settings.
#include "settings/render_settings.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "clraster_types.h"

namespace clr {

namespace {

template <typename T>
std::vector<std::string> words_of(const WordTable<T>& table) {
    std::vector<std::string> words;
    for (const auto& entry : table) words.push_back(entry.first);
    return words;
}

std::string joined_words(const std::vector<std::string>& words, const char* separator) {
    std::string out;
    for (const std::string& w : words) out += (out.empty() ? "" : separator) + w;
    return out;
}

template <typename T>
std::string parse_word(const WordTable<T>& table, const std::string& text, T* out) {
    for (const auto& [word, value] : table)
        if (word == text) {
            *out = value;
            return "";
        }
    return "expected " + allowed_words(words_of(table));
}

template <typename T>
std::string word_of(const WordTable<T>& table, T value) {
    for (const auto& [word, v] : table)
        if (v == value) return word;
    return "?";
}

// The whole text as a number, or false.
bool read_long(const std::string& text, long* out) {
    char* end = nullptr;
    *out = std::strtol(text.c_str(), &end, 10);
    return !text.empty() && *end == '\0';
}

bool read_float(const std::string& text, float* out) {
    char* end = nullptr;
    *out = std::strtof(text.c_str(), &end);
    return !text.empty() && *end == '\0' && std::isfinite(*out);
}

// Nine significant digits read back as the same float.
std::string float_text(float v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.9g", double(v));
    return buffer;
}

std::string integer_problem(long lo, long hi) {
    return "expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi);
}

std::string parse_size(const std::string& text, int* out) {
    long v = 0;
    if (!read_long(text, &v) || v < 1 || v > CLR_MAX_VIEWPORT) return integer_problem(1, CLR_MAX_VIEWPORT);
    *out = int(v);
    return "";
}

SettingOption basic_option(std::string name, SettingOption::Kind kind, std::string value_form,
                           std::string help, long lo = 0, long hi = 0) {
    return SettingOption{std::move(name), kind,   std::move(value_form), std::move(help), lo, hi, {},
                         nullptr,         nullptr};
}

// An image size in pixels, 1 to CLR_MAX_VIEWPORT, held in `field`.
template <int RenderSettings::*field>
SettingOption size_option(std::string name, std::string value_form, std::string help) {
    SettingOption o = basic_option(std::move(name), SettingOption::Kind::Integer, std::move(value_form),
                                   std::move(help), 1, CLR_MAX_VIEWPORT);
    o.parse = [](const std::string& t, RenderSettings& s) { return parse_size(t, &(s.*field)); };
    o.format = [](const RenderSettings& s) { return std::to_string(s.*field); };
    return o;
}

// An option whose value is one word of `table`, held in `field`.
template <typename T, T RenderSettings::*field, const WordTable<T>& (*table)()>
SettingOption word_option(std::string name, std::string help) {
    std::vector<std::string> words = words_of(table());
    SettingOption o =
        basic_option(std::move(name), SettingOption::Kind::Word, joined_words(words, "|"), std::move(help));
    o.words = std::move(words);
    o.parse = [](const std::string& t, RenderSettings& s) { return parse_word(table(), t, &(s.*field)); };
    o.format = [](const RenderSettings& s) { return word_of(table(), s.*field); };
    return o;
}

std::vector<SettingOption> make_options() {
    using Kind = SettingOption::Kind;
    std::vector<SettingOption> options;
    options.push_back(
        size_option<&RenderSettings::width>("width", "W", "image width in pixels (default 1024)"));
    options.push_back(
        size_option<&RenderSettings::height>("height", "H", "image height in pixels (default 768)"));
    options.push_back(word_option<LightMode, &RenderSettings::light, light_words>(
        "light",
        "scene: the scene's lights (a headlight if none), vertex colours and emissive (default); "
        "headlight: exactly the reference conventions"));
    options.push_back(word_option<ShadingMode, &RenderSettings::shading, shading_words>(
        "shading",
        "per-fragment lighting (default), per-vertex lighting interpolated, or per-vertex lighting of "
        "each triangle's first vertex"));
    options.push_back(word_option<bool, &RenderSettings::specular, specular_words>(
        "specular", "off: Lambert only (default on)"));
    options.push_back(word_option<FilterChoice, &RenderSettings::filter, filter_words>(
        "filter",
        "texture filtering: the glTF samplers' (default; trilinear with --light headlight), or one "
        "filter for every texture"));
    SettingOption ambient = basic_option("ambient", Kind::Number, "A", "ambient factor (default 0.1)");
    ambient.parse = [](const std::string& t, RenderSettings& s) -> std::string {
        float v = 0.0f;
        if (!read_float(t, &v) || !(v >= 0.0f)) return "expected a number >= 0";
        s.ambient = v;
        return "";
    };
    ambient.format = [](const RenderSettings& s) { return float_text(s.ambient); };
    options.push_back(ambient);
    SettingOption attenuation =
        basic_option("attenuation", Kind::Triple, "KC,KL,KQ",
                     "point/spot light attenuation 1/(kc + kl c + kq c^2) (default 0,0,1)");
    attenuation.parse = [](const std::string& t, RenderSettings& s) -> std::string {
        std::vector<std::string> parts(1);
        for (char c : t) {
            if (c == ',')
                parts.emplace_back();
            else
                parts.back() += c;
        }
        glm::vec3 k(0.0f);
        for (size_t i = 0; i < parts.size(); ++i)
            if (parts.size() != 3 || !read_float(parts[i], &k[int(i)]) || !(k[int(i)] >= 0.0f))
                return "expected KC,KL,KQ >= 0";
        s.attenuation = k;
        return "";
    };
    attenuation.format = [](const RenderSettings& s) {
        return float_text(s.attenuation.x) + "," + float_text(s.attenuation.y) + "," +
               float_text(s.attenuation.z);
    };
    options.push_back(attenuation);
    options.push_back(word_option<CoverageChoice, &RenderSettings::coverage, coverage_words>(
        "coverage",
        "binned: triangles binned to 8x8 tiles, each tile resolved privately (auto on CPUs); atomic: one "
        "64-bit atomic min per fragment (auto elsewhere); atomic32: the two-pass 32-bit fallback. Same "
        "image."));
    options.push_back(word_option<bool, &RenderSettings::general_kernels, kernel_words>(
        "kernels",
        "kernels built for what the scene needs (default), or one program with every feature decided "
        "at run time (same image)"));
    SettingOption samples =
        basic_option("samples", Kind::Integer, "1|4|16",
                     "samples per pixel on an ordered 1x1, 2x2 or 4x4 grid, each shaded and box-filtered "
                     "in linear light (default 1); W and H times 1, 2 or 4 must not exceed 16384; "
                     "render passes need 1",
                     1, 64);
    samples.parse = [](const std::string& t, RenderSettings& s) -> std::string {
        long v = 0;
        // 64 is the oracle's; settings_problem refuses it elsewhere.
        if (!read_long(t, &v) || samples_per_axis(int(std::clamp(v, 0L, 65L)), true) == 0)
            return samples_problem(0, 1, 1);
        s.samples = int(v);
        return "";
    };
    samples.format = [](const RenderSettings& s) { return std::to_string(s.samples); };
    options.push_back(samples);
    options.push_back(word_option<int, &RenderSettings::shading_width, shading_width_words>(
        "shading-width",
        "pixels per work-item in shading: a SIMD run of 8 or 16 on CPUs and 1 elsewhere (auto), or "
        "one width whatever the device. Same visibility; colour within the oracle's bound."));
    options.push_back(word_option<int, &RenderSettings::setup_width, setup_width_words>(
        "setup-width",
        "vertices and triangles per work-item in the vertex transform and triangle setup: 16 or 8 in "
        "SIMD vectors on CPUs and 1 elsewhere (auto), or one width whatever the device. Bit-identical "
        "results at every width."));
    return options;
}

}  // namespace

// Each table is a function-local static, built on first use whatever the order of static
// initialisation.
#define CLR_DEFINE_WORDS(T, function, ...)               \
    const WordTable<T>& function() {                     \
        static const WordTable<T> words = {__VA_ARGS__}; \
        return words;                                    \
    }

CLR_DEFINE_WORDS(LightMode, light_words, {"scene", LightMode::Scene}, {"headlight", LightMode::Headlight})

CLR_DEFINE_WORDS(ShadingMode, shading_words, {"phong", ShadingMode::Phong}, {"gouraud", ShadingMode::Gouraud},
                 {"flat", ShadingMode::Flat})

CLR_DEFINE_WORDS(FilterChoice, filter_words, {"sampler", FilterChoice::Sampler},
                 {"nearest", FilterChoice::Nearest}, {"bilinear", FilterChoice::Bilinear},
                 {"trilinear", FilterChoice::Trilinear})

CLR_DEFINE_WORDS(CoverageChoice, coverage_words, {"auto", CoverageChoice::Auto},
                 {"binned", CoverageChoice::Binned}, {"atomic", CoverageChoice::Atomic},
                 {"atomic32", CoverageChoice::Atomic32})

CLR_DEFINE_WORDS(bool, specular_words, {"on", true}, {"off", false})

CLR_DEFINE_WORDS(bool, kernel_words, {"specialized", false}, {"general", true})

CLR_DEFINE_WORDS(int, shading_width_words, {"auto", 0}, {"1", 1}, {"8", 8}, {"16", 16})

CLR_DEFINE_WORDS(int, setup_width_words, {"auto", 0}, {"1", 1}, {"8", 8}, {"16", 16})
#undef CLR_DEFINE_WORDS

std::string allowed_words(const std::vector<std::string>& words) {
    std::string out;
    for (size_t i = 0; i < words.size(); ++i)
        out += (i == 0 ? "" : i + 1 == words.size() ? " or " : ", ") + ("'" + words[i] + "'");
    return out;
}

const std::vector<SettingOption>& setting_options() {
    static const std::vector<SettingOption> options = [] {
        std::vector<SettingOption> made = make_options();
        // One option per listed field, in the listed order (a test checks each sets its own field).
        std::vector<std::string> listed;
#define CLR_SETTINGS_NAME(field, name) listed.push_back(name);
        CLR_RENDER_SETTINGS_FIELDS(CLR_SETTINGS_NAME)
#undef CLR_SETTINGS_NAME
        bool same = made.size() == listed.size();
        for (size_t i = 0; same && i < made.size(); ++i) same = made[i].name == listed[i];
        if (!same) std::abort();  // a programming error no input can cause
        return made;
    }();
    return options;
}

const SettingOption* find_setting_option(const std::string& name) {
    for (const SettingOption& o : setting_options())
        if (o.name == name) return &o;
    return nullptr;
}

bool operator==(const RenderSettings& a, const RenderSettings& b) {
#define CLR_SETTINGS_EQUAL(field, name) &&a.field == b.field
    return true CLR_RENDER_SETTINGS_FIELDS(CLR_SETTINGS_EQUAL);
#undef CLR_SETTINGS_EQUAL
}

std::string settings_key(const RenderSettings& settings) {
    std::string key;
    for (const SettingOption& o : setting_options())
        key += (key.empty() ? "" : " ") + o.name + "=" + o.format(settings);
    return key;
}

std::pair<std::string, std::string> settings_problem(const RenderSettings& settings, bool allow_64_samples) {
    const std::string problem =
        samples_problem(settings.samples, settings.width, settings.height, allow_64_samples);
    if (!problem.empty()) return {"samples", problem};
    return {"", ""};
}

uint32_t shading_code(ShadingMode mode) {
    // Indexed by ShadingMode: Flat, Gouraud, Phong.
    static constexpr uint32_t codes[] = {CLR_SHADING_FLAT, CLR_SHADING_GOURAUD, CLR_SHADING_PHONG};
    return codes[size_t(mode)];
}

void filter_codes(const RenderSettings& settings, uint32_t* min_filter, uint32_t* mag_filter) {
    FilterChoice filter = settings.filter;
    if (filter == FilterChoice::Sampler && settings.light == LightMode::Headlight)
        filter = FilterChoice::Trilinear;
    switch (filter) {
        case FilterChoice::Nearest:
            *min_filter = *mag_filter = CLR_FILTER_NEAREST;
            break;
        case FilterChoice::Bilinear:
            *min_filter = *mag_filter = CLR_FILTER_LINEAR;
            break;
        case FilterChoice::Trilinear:
            *min_filter = CLR_FILTER_LINEAR_MIPMAP_LINEAR;
            *mag_filter = CLR_FILTER_LINEAR;
            break;
        case FilterChoice::Sampler:
            *min_filter = *mag_filter = CLR_FILTER_FROM_SAMPLER;
            break;
    }
}

int samples_per_axis(int samples, bool allow_64) {
    switch (samples) {
        case 1:
            return 1;
        case 4:
            return 2;
        case 16:
            return 4;
        case 64:
            return allow_64 ? 8 : 0;
        default:
            return 0;
    }
}

std::string samples_problem(int samples, int width, int height, bool allow_64) {
    const int k = samples_per_axis(samples, allow_64);
    if (k == 0) return allow_64 ? "expected 1, 4, 16 or 64" : "expected 1, 4 or 16";
    if (long(width) * k > CLR_MAX_VIEWPORT || long(height) * k > CLR_MAX_VIEWPORT)
        return "the sample grid of " + std::to_string(long(width) * k) + "x" +
               std::to_string(long(height) * k) + " for " + std::to_string(width) + "x" +
               std::to_string(height) + " exceeds the " + std::to_string(CLR_MAX_VIEWPORT) +
               "-pixel viewport limit";
    return "";
}

}  // namespace clr
