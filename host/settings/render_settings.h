// render_settings.h: how a frame is rendered (RenderSettings), the words and values of every render
// option, and the kernel codes derived from them. The CLI's options, a batch job's keys, the
// generated --help and the grouping of batch renders all read the one option table here, so an
// option added here is accepted everywhere. No OpenCL header is reachable from here: the oracle,
// the scene code and the batch job description include this.
#pragma once

#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <utility>
#include <vector>

namespace clr {

enum class LightMode {
    Scene,      // the scene's KHR_lights_punctual lights (a headlight when it has none), vertex
                // colours and emissive
    Headlight,  // exactly CONVENTIONS.md: one headlight, no vertex colours, no emissive
};

enum class ShadingMode { Flat, Gouraud, Phong };  // CONVENTIONS.md "Light and shading"

// --filter: the samplers' own filters, or one filter for every texture. The headlight
// (CONVENTIONS.md) filters trilinearly whatever the samplers say.
enum class FilterChoice { Sampler, Nearest, Bilinear, Trilinear };

// --coverage: binned on CPUs and atomic elsewhere (auto), or one path whatever the device; all
// give the same visibility buffer. atomic: 64-bit atomics, or the 32-bit fallback without them.
enum class CoverageChoice { Auto, Atomic, Atomic32, Binned };

struct RenderSettings {
    int width = 1024, height = 768;
    LightMode light = LightMode::Scene;
    ShadingMode shading = ShadingMode::Phong;
    bool specular = true;  // false: Lambert only
    FilterChoice filter = FilterChoice::Sampler;
    float ambient = 0.1f;                            // La = ambient x base colour (CONVENTIONS.md)
    glm::vec3 attenuation{0.0f, 0.0f, 1.0f};         // kc, kl, kq of point and spot lights
    CoverageChoice coverage = CoverageChoice::Auto;  // --coverage
    bool general_kernels = false;                    // one program for every scene, no specialisation
    // Supersampling: 1, 4 or 16 samples per pixel on an ordered grid (k x k sub-pixel positions
    // at the centres of the sub-cells, k = 1, 2, 4), shaded at every sample (the pipeline renders
    // a k width x k height viewport with the same camera) and box-filtered in linear light.
    int samples = 1;
    // --shading-width: pixels per work-item in shading. 0 (auto): a SIMD run per work-item on CPU
    // devices (16 where the device's native float vectors are that wide, else 8), one pixel
    // elsewhere; or 1, 8, 16 whatever the device. Every width gives the same visibility, and
    // colour within the oracle's bound.
    int shading_width = 0;
    // --setup-width: vertices and triangles per work-item in triangle setup, chosen like
    // shading_width (0, auto: 16 or 8 on CPU devices, 1 elsewhere). Every width gives bit-identical
    // window positions and triangle records.
    int setup_width = 0;
};

// Every field of RenderSettings with the name of its option (--NAME on the command line, "NAME"
// in a batch job). Equality, settings_key and the option table are built from this list, and the
// static_asserts below stop a field added to the struct but not here from compiling.
#define CLR_RENDER_SETTINGS_FIELDS(X) \
    X(width, "width")                 \
    X(height, "height")               \
    X(light, "light")                 \
    X(shading, "shading")             \
    X(specular, "specular")           \
    X(filter, "filter")               \
    X(ambient, "ambient")             \
    X(attenuation, "attenuation")     \
    X(coverage, "coverage")           \
    X(general_kernels, "kernels")     \
    X(samples, "samples")             \
    X(shading_width, "shading-width") \
    X(setup_width, "setup-width")

namespace settings_detail {
// Converts to anything, so T{AnyField, ...} compiles for as many fields as the aggregate T has.
struct AnyField {
    template <typename T>
    operator T() const;
};
template <typename T, typename... Fields>
constexpr auto brace_initializable(int) -> decltype(T{Fields{}...}, true) {
    return true;
}
template <typename T, typename... Fields>
constexpr bool brace_initializable(...) {
    return false;
}
template <typename T, typename... Fields>
constexpr size_t aggregate_field_count() {
    if constexpr (brace_initializable<T, Fields..., AnyField>(0))
        return aggregate_field_count<T, Fields..., AnyField>();
    else
        return sizeof...(Fields);
}
#define CLR_SETTINGS_COUNT_FIELD(field, name) +1
constexpr size_t kListedFieldCount = 0 CLR_RENDER_SETTINGS_FIELDS(CLR_SETTINGS_COUNT_FIELD);
#undef CLR_SETTINGS_COUNT_FIELD
// The listed fields in the listed order: same size as RenderSettings unless a type differs.
struct ListedFields {
#define CLR_SETTINGS_MIRROR_FIELD(field, name) decltype(RenderSettings::field) field;
    CLR_RENDER_SETTINGS_FIELDS(CLR_SETTINGS_MIRROR_FIELD)
#undef CLR_SETTINGS_MIRROR_FIELD
};
}  // namespace settings_detail

static_assert(
    settings_detail::aggregate_field_count<RenderSettings>() == settings_detail::kListedFieldCount,
    "a RenderSettings field is missing from CLR_RENDER_SETTINGS_FIELDS (list it and give it an option)");
static_assert(sizeof(RenderSettings) == sizeof(settings_detail::ListedFields),
              "CLR_RENDER_SETTINGS_FIELDS does not list the fields of RenderSettings in order");

// Field by field, every listed field.
bool operator==(const RenderSettings& a, const RenderSettings& b);
inline bool operator!=(const RenderSettings& a, const RenderSettings& b) {
    return !(a == b);
}
// "width=1024 height=768 light=scene ...": every option in its CLI text form, so equal keys mean
// equal settings (floats are written with enough digits to read back exactly).
std::string settings_key(const RenderSettings& settings);

// The words of an option that takes one of a few words, in the order --help lists them.
template <typename T>
using WordTable = std::vector<std::pair<std::string, T>>;
const WordTable<LightMode>& light_words();
const WordTable<ShadingMode>& shading_words();
const WordTable<FilterChoice>& filter_words();
const WordTable<CoverageChoice>& coverage_words();
const WordTable<bool>& specular_words();      // on, off
const WordTable<bool>& kernel_words();        // specialized, general (general_kernels)
const WordTable<int>& shading_width_words();  // auto (0), 1, 8, 16
const WordTable<int>& setup_width_words();    // auto (0), 1, 8, 16

// "'phong', 'gouraud' or 'flat'": the allowed words, for messages.
std::string allowed_words(const std::vector<std::string>& words);

// One render option, for the command line and batch jobs alike.
struct SettingOption {
    enum class Kind {
        Integer,  // a whole number from `lo` to `hi`
        Number,   // a finite number >= 0
        Word,     // one of `words`
        Triple,   // three numbers >= 0, "KC,KL,KQ" on the command line, [KC, KL, KQ] in a job
    };
    std::string name;  // --NAME on the command line, "NAME" in a batch job
    Kind kind = Kind::Word;
    std::string value_form;          // for --help: "W", "phong|gouraud|flat", "KC,KL,KQ"
    std::string help;                // what it does, for --help
    long lo = 0, hi = 0;             // Kind::Integer
    std::vector<std::string> words;  // Kind::Word, in help order
    // Reads a value in the command line's text form into its field; returns what is wrong with it
    // ("expected 'on' or 'off'") or "". Checks only the value itself: settings_problem checks
    // what depends on several options.
    std::string (*parse)(const std::string& text, RenderSettings& settings) = nullptr;
    // The field's value in the same text form: parse(format(s)) sets the field to what s holds.
    std::string (*format)(const RenderSettings& settings) = nullptr;
};

// Every option, one per field of CLR_RENDER_SETTINGS_FIELDS, in that order.
const std::vector<SettingOption>& setting_options();
const SettingOption* find_setting_option(const std::string& name);  // nullptr for an unknown name

// What is wrong with a combination of options (the sample grid beyond the viewport limit), as
// {option name, problem}, or {"", ""} when nothing is.
std::pair<std::string, std::string> settings_problem(const RenderSettings& settings,
                                                     bool allow_64_samples = false);

// k for `samples` = k x k samples per pixel (1, 4, 16; 64 too with allow_64, for the oracle), or
// 0 for any other count.
int samples_per_axis(int samples, bool allow_64 = false);
// What is wrong with rendering `samples` per pixel at width x height ("expected 1, 4 or 16", or
// the sample grid beyond CLR_MAX_VIEWPORT), or "" when nothing is; for one-line errors that
// name the option.
std::string samples_problem(int samples, int width, int height, bool allow_64 = false);

// The kernels' codes for the settings (clraster_types.h): CLR_SHADING_* for the shading mode, and
// the CLR_FILTER_* (min, mag) pair for the filter (CLR_FILTER_FROM_SAMPLER for Sampler; trilinear
// under the headlight, as CONVENTIONS.md says).
uint32_t shading_code(ShadingMode mode);
void filter_codes(const RenderSettings& settings, uint32_t* min_filter, uint32_t* mag_filter);

}  // namespace clr
