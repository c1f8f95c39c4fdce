// The render settings (host/settings/render_settings.h): every option sets its own field and no
// other, every field has an option, keys and equality see every field, the words round-trip, and
// the headers of the settings, the oracle, the scene code and the batch job reach no OpenCL header.
#include "batch/job.h"
#include "batch/job_file.h"
#include "batch/output_pattern.h"
#include "batch/report.h"
#include "batch/runner.h"
#include "batch/shard.h"
#include "oracle/reference_renderer.h"
#include "scene/camera.h"
#include "scene/gltf_loader.h"
#include "scene/scene.h"
#include "scene/synthetic_scenes.h"
#include "scene/textures.h"
#include "settings/render_settings.h"

// Checked before anything else is included: these headers must compile without OpenCL.
#if defined(CL_HPP_) || defined(__OPENCL_CL_H) || defined(__CL_PLATFORM_H)
#error "an OpenCL header is reachable from the settings, oracle, scene or batch headers"
#endif

#include <catch2/catch.hpp>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "clraster_types.h"

namespace {

using clr::RenderSettings;
using clr::SettingOption;

// The names of the fields that differ between a and b.
std::vector<std::string> differing_fields(const RenderSettings& a, const RenderSettings& b) {
    std::vector<std::string> names;
#define CLR_TEST_DIFFERS(field, name) \
    if (!(a.field == b.field)) names.push_back(name);
    CLR_RENDER_SETTINGS_FIELDS(CLR_TEST_DIFFERS)
#undef CLR_TEST_DIFFERS
    return names;
}

// Values in the option's text form worth trying; the first that parses and changes the default
// settings is the one tested.
std::vector<std::string> candidate_values(const SettingOption& option) {
    switch (option.kind) {
        case SettingOption::Kind::Word:
            return option.words;
        case SettingOption::Kind::Integer:
            return {std::to_string(option.lo), "4", "16", std::to_string(option.hi)};
        case SettingOption::Kind::Number:
            return {"0.5", "2"};
        case SettingOption::Kind::Triple:
            return {"1,0.5,0.25"};
    }
    return {};
}

RenderSettings changed_by(const SettingOption& option) {
    const RenderSettings defaults;
    for (const std::string& value : candidate_values(option)) {
        RenderSettings s;
        if (option.parse(value, s).empty() && s != defaults) return s;
    }
    FAIL("option " << option.name << ": no candidate value changes the defaults");
    return defaults;
}

}  // namespace

TEST_CASE("settings: every option sets exactly its own field, and every field has one option", "[settings]") {
    std::set<std::string> fields_set;
    std::vector<std::string> listed;
#define CLR_TEST_LIST(field, name) listed.push_back(name);
    CLR_RENDER_SETTINGS_FIELDS(CLR_TEST_LIST)
#undef CLR_TEST_LIST
    REQUIRE(clr::setting_options().size() == listed.size());
    const RenderSettings defaults;
    for (const SettingOption& option : clr::setting_options()) {
        INFO("option " << option.name);
        const RenderSettings changed = changed_by(option);
        const std::vector<std::string> differing = differing_fields(defaults, changed);
        REQUIRE(differing.size() == 1);
        CHECK(differing[0] == option.name);
        CHECK(fields_set.insert(differing[0]).second);
        CHECK(clr::settings_key(changed) != clr::settings_key(defaults));
        CHECK_FALSE(changed == defaults);
        // The text form round-trips: format, then parse into the defaults, gives the same settings.
        RenderSettings again;
        CHECK(option.parse(option.format(changed), again).empty());
        CHECK(again == changed);
        CHECK(clr::settings_key(again) == clr::settings_key(changed));
        CHECK(clr::find_setting_option(option.name) == &option);
    }
    CHECK(fields_set.size() == listed.size());
    CHECK(clr::find_setting_option("no-such-option") == nullptr);
}

TEST_CASE("settings: keys tell apart settings that differ by one float bit", "[settings]") {
    RenderSettings a, b;
    b.ambient = std::nextafter(a.ambient, 1.0f);
    CHECK(clr::settings_key(a) != clr::settings_key(b));
    CHECK(a != b);
    b = a;
    b.attenuation.y = std::nextafter(0.0f, 1.0f);
    CHECK(clr::settings_key(a) != clr::settings_key(b));
    // The key reads back: every option's part parses into the same settings.
    RenderSettings read;
    for (const SettingOption& option : clr::setting_options())
        CHECK(option.parse(option.format(b), read).empty());
    CHECK(read == b);
}

TEST_CASE("settings: bad values name the allowed words or the range", "[settings][errors]") {
    for (const SettingOption& option : clr::setting_options()) {
        INFO("option " << option.name);
        RenderSettings s;
        const std::string problem = option.parse("nonsense", s);
        CHECK(s == RenderSettings{});
        REQUIRE_FALSE(problem.empty());
        if (option.kind == SettingOption::Kind::Word) {
            CHECK(problem == "expected " + clr::allowed_words(option.words));
            for (const std::string& word : option.words)
                CHECK(problem.find("'" + word + "'") != std::string::npos);
        }
    }
    RenderSettings s;
    CHECK(clr::find_setting_option("width")->parse("0", s) ==
          "expected an integer from 1 to " + std::to_string(CLR_MAX_VIEWPORT));
    CHECK(clr::find_setting_option("samples")->parse("3", s) == "expected 1, 4 or 16");
    CHECK(clr::find_setting_option("attenuation")->parse("1,2", s) == "expected KC,KL,KQ >= 0");
    CHECK(clr::find_setting_option("attenuation")->parse("1,-2,0", s) == "expected KC,KL,KQ >= 0");
    CHECK(clr::find_setting_option("ambient")->parse("-1", s) == "expected a number >= 0");
    CHECK(s == RenderSettings{});
    // 64 samples is the oracle's only; the grid limit depends on the size.
    s.samples = 64;
    CHECK(clr::settings_problem(s).first == "samples");
    CHECK(clr::settings_problem(s, true).first.empty());
    s.samples = 16;
    s.width = CLR_MAX_VIEWPORT / 2;
    CHECK(clr::settings_problem(s).second.find("viewport limit") != std::string::npos);
}

TEST_CASE("settings: the kernel codes of the shading modes and filters", "[settings]") {
    std::set<uint32_t> codes;
    for (const auto& [word, mode] : clr::shading_words()) codes.insert(clr::shading_code(mode));
    CHECK(codes == std::set<uint32_t>{CLR_SHADING_FLAT, CLR_SHADING_GOURAUD, CLR_SHADING_PHONG});
    CHECK(clr::shading_code(clr::ShadingMode::Flat) == CLR_SHADING_FLAT);
    CHECK(clr::shading_code(clr::ShadingMode::Gouraud) == CLR_SHADING_GOURAUD);

    RenderSettings s;
    uint32_t min_filter = 0, mag_filter = 0;
    clr::filter_codes(s, &min_filter, &mag_filter);
    CHECK(min_filter == CLR_FILTER_FROM_SAMPLER);
    CHECK(mag_filter == CLR_FILTER_FROM_SAMPLER);
    // The headlight's conventions filter trilinearly whatever the samplers say.
    s.light = clr::LightMode::Headlight;
    clr::filter_codes(s, &min_filter, &mag_filter);
    uint32_t trilinear_min = 0, trilinear_mag = 0;
    RenderSettings trilinear;
    trilinear.filter = clr::FilterChoice::Trilinear;
    clr::filter_codes(trilinear, &trilinear_min, &trilinear_mag);
    CHECK(min_filter == trilinear_min);
    CHECK(mag_filter == trilinear_mag);
    CHECK(trilinear_min == CLR_FILTER_LINEAR_MIPMAP_LINEAR);
    s.filter = clr::FilterChoice::Nearest;
    clr::filter_codes(s, &min_filter, &mag_filter);
    CHECK(min_filter == CLR_FILTER_NEAREST);
    CHECK(mag_filter == CLR_FILTER_NEAREST);
}
