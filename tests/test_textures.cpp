// test_textures.cpp: texture sampling, mip chains and level of detail against a host reference
// written here from the OpenGL 4.6 / glTF definitions, never from the kernels:
//   - sample_texture_points (kernels/texture_sampling.cl, one point per work-item) and
//     sample_texture_points_lanes (kernels/shade_spans.cl, 8 and 16 points per work-item in
//     vectors) against a double-precision sampler of the 8-bit texels, for every wrap mode at and
//     around the edges, every filter and many LODs, on random textures of 5x3, 1x1, 64x32 and 7x1
//     texels (sRGB and linear);
//   - build_mip_chain and build_texture_upload (16-bit linear colour texels, 8-bit data texels of
//     only the channels read) against an independent box filter and the exact sRGB decode;
//   - the 8-bit data formats (RGBA8, RG8, R8 from any channel): the per-pixel and vector filters
//     give the same floats for every filter and wrap mode, within the bound of the oracle's
//     (host/oracle) double sampler, 0 in the channels not stored;
//   - an image used both as colour and as data: two records, and the oracle's frame;
//   - a checkerboard plane at a grazing angle, whose LOD is worked out analytically per pixel;
//   - UVs near +-10^6 render the image of the same UVs near 0.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <functional>
#include <glm/gtc/matrix_transform.hpp>
#include <iterator>
#include <random>
#include <sstream>

#include "oracle/reference_texture_sampling.h"
#include "pipeline/scene_packing.h"
#include "pipeline/specialization.h"
#include "scene/synthetic_scenes.h"
#include "scene/textures.h"
#include "test_support.h"

using namespace test_support;

namespace {

// ---- the host reference ----------------------------------------------------------------------

struct ReferenceLevel {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;
    const uint8_t* texel(int x, int y) const { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
};

// Distance of v * 255 from the nearest rounding boundary (k + 0.5), to show that a reference byte
// is not a coin toss between two exact evaluations.
double distance_from_rounding_boundary(double v) {
    double scaled = v * 255.0;
    return std::abs(scaled - std::floor(scaled) - 0.5);
}

// CONVENTIONS.md "Textures": each level halves (floor, at least 1) and averages the 2x2 texels
// (2x+i, 2y+j) of the level above with coordinates clamped to its last row and column; sRGB RGB
// in linear light, alpha (and every channel of a linear texture) as integers rounded half up.
// closest_tie: the smallest distance_from_rounding_boundary over every sRGB average.
std::vector<ReferenceLevel> reference_mip_chain(int width, int height, const std::vector<uint8_t>& rgba,
                                                bool srgb, double* closest_tie = nullptr) {
    std::vector<ReferenceLevel> chain{{width, height, rgba}};
    double tie = 1.0;
    while (chain.back().width > 1 || chain.back().height > 1) {
        const ReferenceLevel& above = chain.back();
        ReferenceLevel level;
        level.width = std::max(1, above.width / 2);
        level.height = std::max(1, above.height / 2);
        for (int y = 0; y < level.height; ++y)
            for (int x = 0; x < level.width; ++x) {
                const uint8_t* taps[4] = {
                    above.texel(std::min(2 * x, above.width - 1), std::min(2 * y, above.height - 1)),
                    above.texel(std::min(2 * x + 1, above.width - 1), std::min(2 * y, above.height - 1)),
                    above.texel(std::min(2 * x, above.width - 1), std::min(2 * y + 1, above.height - 1)),
                    above.texel(std::min(2 * x + 1, above.width - 1), std::min(2 * y + 1, above.height - 1))};
                for (int c = 0; c < 4; ++c) {
                    if (srgb && c < 3) {
                        double light = 0.0;
                        for (const uint8_t* t : taps) light += srgb_byte_to_linear(t[c]);
                        double encoded = clr::srgb_encode(light / 4.0);
                        tie = std::min(tie, distance_from_rounding_boundary(encoded));
                        level.rgba.push_back(uint8_t(std::floor(encoded * 255.0 + 0.5)));
                    } else {
                        int sum = taps[0][c] + taps[1][c] + taps[2][c] + taps[3][c];
                        level.rgba.push_back(uint8_t((sum + 2) / 4));
                    }
                }
            }
        chain.push_back(std::move(level));
    }
    if (closest_tie) *closest_tie = tie;
    return chain;
}

// A texture as the reference samples it: its mip chain and its sampler state (CLR_* codes).
struct ReferenceTexture {
    std::vector<ReferenceLevel> levels;
    bool srgb = true;
    uint32_t wrap_s = CLR_WRAP_REPEAT, wrap_t = CLR_WRAP_REPEAT;
    uint32_t min_filter = CLR_FILTER_LINEAR_MIPMAP_LINEAR, mag_filter = CLR_FILTER_LINEAR;
};

// GL 4.6 table 8.20, on integer texel coordinates (what nearest and linear filtering fetch).
int wrap_texel_index(int64_t i, int size, uint32_t mode) {
    const int64_t n = size;
    if (mode == CLR_WRAP_CLAMP) return int(std::clamp<int64_t>(i, 0, n - 1));
    if (mode == CLR_WRAP_REPEAT) return int(((i % n) + n) % n);
    // MIRRORED_REPEAT: (size - 1) - mirror((i mod 2 size) - size), mirror(a) = a >= 0 ? a : -(1 + a)
    int64_t a = ((i % (2 * n)) + 2 * n) % (2 * n) - n;
    return int((n - 1) - (a >= 0 ? a : -(1 + a)));
}

glm::dvec4 texel_value(const ReferenceTexture& t, const ReferenceLevel& level, int x, int y) {
    const uint8_t* b = level.texel(x, y);
    glm::dvec4 v(b[0] / 255.0, b[1] / 255.0, b[2] / 255.0, b[3] / 255.0);
    if (t.srgb)
        for (int c = 0; c < 3; ++c) v[c] = srgb_byte_to_linear(b[c]);  // decode before filtering
    return v;
}

// GL 4.6 8.14.2: NEAREST takes texel floor(u w); LINEAR blends the four around u w - 1/2 with the
// fractional weights, each index wrapped on its own axis.
glm::dvec4 sample_reference_level(const ReferenceTexture& t, int k, double u, double v, bool linear) {
    const ReferenceLevel& level = t.levels[size_t(k)];
    const int w = level.width, h = level.height;
    if (!linear) {
        return texel_value(t, level, wrap_texel_index(int64_t(std::floor(u * w)), w, t.wrap_s),
                           wrap_texel_index(int64_t(std::floor(v * h)), h, t.wrap_t));
    }
    const double x = u * w - 0.5, y = v * h - 0.5;
    const int64_t i0 = int64_t(std::floor(x)), j0 = int64_t(std::floor(y));
    const double a = x - std::floor(x), b = y - std::floor(y);
    const int xs[2] = {wrap_texel_index(i0, w, t.wrap_s), wrap_texel_index(i0 + 1, w, t.wrap_s)};
    const int ys[2] = {wrap_texel_index(j0, h, t.wrap_t), wrap_texel_index(j0 + 1, h, t.wrap_t)};
    return (1 - a) * (1 - b) * texel_value(t, level, xs[0], ys[0]) +
           a * (1 - b) * texel_value(t, level, xs[1], ys[0]) +
           (1 - a) * b * texel_value(t, level, xs[0], ys[1]) + a * b * texel_value(t, level, xs[1], ys[1]);
}

// GL 4.6 8.14-8.15 for a given lambda: magnification (lambda <= 0: the core profile's c = 0) uses
// the magnification filter on level 0; NEAREST / LINEAR minification stay on level 0;
// *_MIPMAP_NEAREST take level 0 for lambda <= 1/2, else ceil(lambda + 1/2) - 1, at most q;
// *_MIPMAP_LINEAR blend levels floor(lambda) and floor(lambda) + 1 by frac(lambda), or take q
// from lambda >= q.
glm::dvec4 sample_reference(const ReferenceTexture& t, double u, double v, double lod) {
    const int q = int(t.levels.size()) - 1;
    if (lod <= 0.0) return sample_reference_level(t, 0, u, v, t.mag_filter == CLR_FILTER_LINEAR);
    const uint32_t f = t.min_filter;
    if (f == CLR_FILTER_NEAREST || f == CLR_FILTER_LINEAR)
        return sample_reference_level(t, 0, u, v, f == CLR_FILTER_LINEAR);
    const bool linear = f == CLR_FILTER_LINEAR_MIPMAP_NEAREST || f == CLR_FILTER_LINEAR_MIPMAP_LINEAR;
    if (f == CLR_FILTER_NEAREST_MIPMAP_NEAREST || f == CLR_FILTER_LINEAR_MIPMAP_NEAREST) {
        int d = lod <= 0.5 ? 0 : int(std::ceil(lod + 0.5)) - 1;
        return sample_reference_level(t, std::min(d, q), u, v, linear);
    }
    if (lod >= q) return sample_reference_level(t, q, u, v, linear);
    const int d1 = int(std::floor(lod));
    const double frac = lod - d1;
    return (1 - frac) * sample_reference_level(t, d1, u, v, linear) +
           frac * sample_reference_level(t, d1 + 1, u, v, linear);
}

// ---- the kernel under test --------------------------------------------------------------------

std::vector<uint8_t> random_bytes(size_t count, uint32_t seed) {
    std::mt19937 rng(seed);  // mt19937's sequence is fixed by the standard: the same bytes everywhere
    std::vector<uint8_t> bytes(count);
    for (uint8_t& b : bytes) b = uint8_t(rng() >> 24);
    return bytes;
}

clr::Texture random_texture(int width, int height, uint32_t seed) {
    clr::Texture t;
    t.name = std::to_string(width) + "x" + std::to_string(height);
    t.width = width;
    t.height = height;
    t.rgba = random_bytes(size_t(width) * size_t(height) * 4, seed);
    return t;
}

struct SamplePoint {
    float u, v, lod;
};

// Runs sample_texture_points (lanes 1) or the vector filters of sample_texture_points_lanes
// (lanes 8 or 16, built with that CLR_SHADE_LANES) on one uploaded texture with the given record
// (its level offsets from build_texture_upload, its sampler state set by the test).
class KernelSampler {
  public:
    explicit KernelSampler(const std::string& options, int lanes = 1)
        : runner_(options + (lanes == 16 ? " -DCLR_SHADE_LANES=16" : "")), lanes_(lanes) {}

    // `places`: with the vector filters, the record whose size, levels, wraps and filters place
    // the samples (a sample group's first map); none: the record itself.
    std::vector<glm::vec4> sample(const clr::TextureUpload& upload, const TextureRecord& record,
                                  const std::vector<SamplePoint>& points, const FrameParams& frame,
                                  const TextureRecord* places = nullptr) {
        clr::Pipeline& p = runner_.p;
        cl::Buffer texels = runner_.input(upload.texels, "test texels");
        std::vector<float> uv_lod;
        for (const SamplePoint& s : points) uv_lod.insert(uv_lod.end(), {s.u, s.v, s.lod});
        std::vector<TextureRecord> table = {record};
        if (places) table.push_back(*places);
        cl::Buffer records = runner_.input(table, "test texture records");
        cl::Buffer coordinates = runner_.input(uv_lod, "test coordinates");
        cl::Buffer frame_buffer = runner_.input(std::vector<FrameParams>{frame}, "test frame");
        cl::Buffer out =
            clr::make_buffer(p, CL_MEM_WRITE_ONLY, std::max<size_t>(16, points.size() * 16), "samples");
        cl::Kernel& k = lanes_ == 1 ? p.sample_texture_points : p.sample_texture_points_lanes;
        cl_uint arg = 0;
        k.setArg(arg++, texels);
        k.setArg(arg++, records);
        k.setArg(arg++, cl_uint(0));
        if (lanes_ != 1) k.setArg(arg++, cl_uint(places ? 1 : 0));
        k.setArg(arg++, coordinates);
        k.setArg(arg++, cl_uint(points.size()));
        k.setArg(arg++, frame_buffer);
        k.setArg(arg++, out);
        clr::launch_1d(p, k, (points.size() + size_t(lanes_) - 1) / size_t(lanes_), false);
        std::vector<float> raw = runner_.read<float>(out, points.size() * 4);
        std::vector<glm::vec4> result(points.size());
        for (size_t i = 0; i < points.size(); ++i)
            result[i] = glm::vec4(raw[4 * i], raw[4 * i + 1], raw[4 * i + 2], raw[4 * i + 3]);
        return result;
    }

  private:
    StageRunner runner_;
    int lanes_;
};

// FrameParams that let each texture record's own filters decide (the general program reads it).
FrameParams sampler_filters_frame() {
    FrameParams f{};
    f.filter_min = CLR_FILTER_FROM_SAMPLER;
    f.filter_mag = CLR_FILTER_FROM_SAMPLER;
    return f;
}

// Coordinates at and around the edges of a texture `size` texels long: 0 and 1 themselves, one
// period out on either side, half a texel in and out of each edge (texel centres), far outside
// (+-10^6, exact in float as multiples of 1/16), and a few random values.
std::vector<float> edge_coordinates(int size, uint32_t seed) {
    const double half = 0.5 / size;
    std::vector<float> c = {0.0f,
                            1.0f,
                            -1.0f,
                            2.0f,
                            -2.0f,
                            0.5f,
                            float(half),
                            float(1.0 - half),
                            float(1.0 + half),
                            float(-half),
                            float(0.3 * half),
                            float(1.0 - 0.3 * half),
                            float(-1.0 - 1.7 * half),
                            0.999f,
                            1.001f,
                            3.7f,
                            -2.3f,
                            1000000.25f,
                            -999999.3125f,
                            1000001.0f};
    std::mt19937 rng(seed);
    for (int i = 0; i < 8; ++i) c.push_back(float(-3.0 + 7.0 * double(rng() >> 8) / 16777216.0));
    return c;
}

// LODs below, at and above every level boundary; exact halves are left to their own test below.
const float kLods[] = {-1.0f, 0.0f, 0.3f, 0.7f, 1.0f, 1.25f, 1.9f, 2.0f, 2.6f, 3.2f, 6.0f, 9.75f, 40.0f};

std::vector<SamplePoint> grid_points(int width, int height, const std::vector<float>& lods) {
    std::vector<SamplePoint> points;
    for (float u : edge_coordinates(width, 11u + uint32_t(width)))
        for (float v : edge_coordinates(height, 23u + uint32_t(height)))
            for (float lod : lods) points.push_back({u, v, lod});
    return points;
}

// Tolerance of the kernel's float sampling against the double reference, per channel (channel
// range 1). The kernel reduces a coordinate by an exact float subtraction to [0, 2) at most
// (mirrored repeat), so u * size carries one rounding of a value below 2 * size: at most
// 2 * size * 2^-24 texels of weight error, hence of value. Blending 4 texels, then 2 levels, adds
// about 12 float operations on values <= 1 (2^-24 each), and the final scale by 1/65535 a few
// more. The texels themselves are 16-bit linear: an sRGB colour byte is stored as its exact decode
// rounded to a multiple of 1/65535, at most half of that (7.6e-6) off, and weights that sum to 1
// keep a blend of such values within the same half step; alpha, b * 257 / 65535, and linear data
// (8-bit, b / 255) are exact.
double sampling_tolerance(int width, int height, bool srgb) {
    return (2.0 * std::max(width, height) + 16.0) * std::ldexp(1.0, -24) + (srgb ? 0.5 / 65535.0 : 0.0);
}

const char* wrap_name(uint32_t w) {
    return w == CLR_WRAP_REPEAT ? "repeat" : w == CLR_WRAP_CLAMP ? "clamp" : "mirror";
}

struct SamplingComparison {
    size_t compared = 0, mismatches = 0;
    double max_error = 0.0;
    std::string first;
};

void compare_samples(const ReferenceTexture& ref, const std::vector<SamplePoint>& points,
                     const std::vector<glm::vec4>& got, double tolerance, const std::string& what,
                     SamplingComparison& c) {
    for (size_t i = 0; i < points.size(); ++i) {
        glm::dvec4 want = sample_reference(ref, points[i].u, points[i].v, points[i].lod);
        double err = 0.0;
        for (int ch = 0; ch < 4; ++ch) err = std::max(err, std::abs(double(got[i][ch]) - want[ch]));
        ++c.compared;
        c.max_error = std::max(c.max_error, err);
        if (!(err <= tolerance)) {
            if (c.mismatches++ == 0) {
                std::ostringstream o;
                o.precision(9);
                o << what << " at (u, v, lod) = (" << points[i].u << ", " << points[i].v << ", "
                  << points[i].lod << "): kernel (" << got[i].x << ", " << got[i].y << ", " << got[i].z
                  << ", " << got[i].w << "), reference (" << want.x << ", " << want.y << ", " << want.z
                  << ", " << want.w << ")";
                c.first = o.str();
            }
        }
    }
}

struct TestTexture {
    clr::Texture texture;
    bool srgb;
};

std::vector<TestTexture> sampling_textures() {
    return {{random_texture(5, 3, 1), true},
            {random_texture(1, 1, 2), true},
            {random_texture(64, 32, 3), true},
            {random_texture(7, 1, 4), false}};
}

// The upload of one texture (one record) as the renderer builds it, read as colour (srgb) or as
// data of the given channels.
clr::TextureUpload upload_of(const clr::Texture& texture, bool srgb, uint32_t channels = 0xFu) {
    clr::Scene scene;
    scene.source = "texture test";
    scene.textures.push_back(texture);
    return clr::build_texture_upload(scene, {{0, srgb, channels}});
}

const uint32_t kWraps[] = {CLR_WRAP_REPEAT, CLR_WRAP_CLAMP, CLR_WRAP_MIRROR};
const uint32_t kMinFilters[] = {CLR_FILTER_NEAREST,
                                CLR_FILTER_LINEAR,
                                CLR_FILTER_NEAREST_MIPMAP_NEAREST,
                                CLR_FILTER_LINEAR_MIPMAP_NEAREST,
                                CLR_FILTER_NEAREST_MIPMAP_LINEAR,
                                CLR_FILTER_LINEAR_MIPMAP_LINEAR};

}  // namespace

// ---- sampling ----------------------------------------------------------------------------------

const int kLaneCounts[] = {1, 8, 16};  // one point per work-item, and the vector filters

TEST_CASE("sample_texture_points matches the GL reference for every wrap mode, filter and LOD",
          "[textures][sampling]") {
    const std::vector<float> lods(std::begin(kLods), std::end(kLods));
    // Consecutive points (one run of lanes) mix LODs, so magnified and minified lanes, levels and
    // blend weights differ within a vector.
    for (int lanes : kLaneCounts) {
        KernelSampler kernel("", lanes);  // no build options: filters come from FrameParams / the records
        for (const TestTexture& tt : sampling_textures()) {
            const clr::Texture& tex = tt.texture;
            clr::TextureUpload upload = upload_of(tex, tt.srgb);
            REQUIRE(upload.records.size() == 1);
            ReferenceTexture ref;
            ref.levels = reference_mip_chain(tex.width, tex.height, tex.rgba, tt.srgb);
            ref.srgb = tt.srgb;
            std::vector<SamplePoint> points = grid_points(tex.width, tex.height, lods);
            const double tolerance = sampling_tolerance(tex.width, tex.height, tt.srgb);
            SamplingComparison c;
            for (uint32_t wrap_s : kWraps)
                for (uint32_t wrap_t : kWraps)
                    for (uint32_t min_filter : kMinFilters)
                        for (uint32_t mag_filter : {CLR_FILTER_NEAREST, CLR_FILTER_LINEAR}) {
                            TextureRecord record = upload.records[0];
                            record.wrap_s = ref.wrap_s = wrap_s;
                            record.wrap_t = ref.wrap_t = wrap_t;
                            record.min_filter = ref.min_filter = min_filter;
                            record.mag_filter = ref.mag_filter = mag_filter;
                            std::vector<glm::vec4> got =
                                kernel.sample(upload, record, points, sampler_filters_frame());
                            std::ostringstream what;
                            what << tex.name << (tt.srgb ? " sRGB" : " linear") << " wrap "
                                 << wrap_name(wrap_s) << "/" << wrap_name(wrap_t) << " min " << min_filter
                                 << " mag " << mag_filter;
                            compare_samples(ref, points, got, tolerance, what.str(), c);
                        }
            INFO(tex.name << ", " << lanes << " lanes: " << c.compared << " samples, max error "
                          << c.max_error << " (tolerance " << tolerance << "); first mismatch: " << c.first);
            CHECK(c.mismatches == 0);
            CHECK(c.compared == points.size() * 9 * 6 * 2);
        }
    }
}

TEST_CASE("a --filter override replaces every sampler's filters, compiled in or at run time",
          "[textures][sampling]") {
    const clr::Texture tex = random_texture(5, 3, 7);
    clr::TextureUpload upload = upload_of(tex, true);
    ReferenceTexture ref;
    ref.levels = reference_mip_chain(tex.width, tex.height, tex.rgba, true);
    ref.wrap_s = CLR_WRAP_MIRROR;
    ref.wrap_t = CLR_WRAP_CLAMP;
    TextureRecord record = upload.records[0];
    record.wrap_s = CLR_WRAP_MIRROR;
    record.wrap_t = CLR_WRAP_CLAMP;
    // The sampler asks for something else than every override, so an ignored override shows.
    record.min_filter = CLR_FILTER_NEAREST_MIPMAP_NEAREST;
    record.mag_filter = CLR_FILTER_NEAREST;
    const std::vector<float> lods(std::begin(kLods), std::end(kLods));
    std::vector<SamplePoint> points = grid_points(tex.width, tex.height, lods);
    struct Override {
        clr::FilterChoice choice;
        uint32_t min_filter, mag_filter;  // what GL filtering the choice stands for
    };
    const Override overrides[] = {
        {clr::FilterChoice::Nearest, CLR_FILTER_NEAREST, CLR_FILTER_NEAREST},
        {clr::FilterChoice::Bilinear, CLR_FILTER_LINEAR, CLR_FILTER_LINEAR},
        {clr::FilterChoice::Trilinear, CLR_FILTER_LINEAR_MIPMAP_LINEAR, CLR_FILTER_LINEAR},
    };
    for (int lanes : kLaneCounts)
        for (const Override& o : overrides) {
            KernelSampler general("", lanes);
            clr::RenderSettings settings;
            settings.filter = o.choice;
            ref.min_filter = o.min_filter;
            ref.mag_filter = o.mag_filter;
            // Specialised: the override is a build option (host/pipeline/specialization.cpp).
            clr::SceneFeatures features;
            features.textures = true;
            KernelSampler specialised(clr::program_options(features, settings), lanes);
            SamplingComparison compiled, runtime;
            compare_samples(ref, points, specialised.sample(upload, record, points, sampler_filters_frame()),
                            sampling_tolerance(5, 3, true), "compiled-in override", compiled);
            // General: the override is FrameParams.filter_min / filter_mag.
            FrameParams frame{};
            clr::filter_codes(settings, &frame.filter_min, &frame.filter_mag);
            compare_samples(ref, points, general.sample(upload, record, points, frame),
                            sampling_tolerance(5, 3, true), "run-time override", runtime);
            INFO(lanes << " lanes, filter " << o.min_filter << "/" << o.mag_filter << ": " << compiled.first
                       << runtime.first);
            CHECK(compiled.mismatches == 0);
            CHECK(runtime.mismatches == 0);
        }
}

TEST_CASE("*_MIPMAP_NEAREST picks level ceil(lod + 1/2) - 1 at exact half LODs, as GL",
          "[textures][sampling]") {
    // GL 4.6 8.14.3: d = 0 for lambda <= 1/2, else ceil(lambda + 1/2) - 1: halves round down.
    const clr::Texture tex = random_texture(64, 32, 5);
    clr::TextureUpload upload = upload_of(tex, true);
    ReferenceTexture ref;
    ref.levels = reference_mip_chain(tex.width, tex.height, tex.rgba, true);
    std::vector<SamplePoint> points = grid_points(tex.width, tex.height, {0.5f, 1.5f, 2.5f, 3.5f});
    for (int lanes : kLaneCounts)
        for (uint32_t min_filter : {CLR_FILTER_NEAREST_MIPMAP_NEAREST, CLR_FILTER_LINEAR_MIPMAP_NEAREST}) {
            KernelSampler kernel("", lanes);
            TextureRecord record = upload.records[0];
            record.min_filter = ref.min_filter = min_filter;
            SamplingComparison c;
            compare_samples(ref, points, kernel.sample(upload, record, points, sampler_filters_frame()),
                            sampling_tolerance(64, 32, true), "min filter " + std::to_string(min_filter), c);
            INFO(lanes << " lanes: " << c.mismatches << " of " << c.compared
                       << " differ; first: " << c.first);
            CHECK(c.mismatches == 0);
        }
}

TEST_CASE("repeat wraps a coordinate a hair below 0 to the last texel", "[textures][sampling]") {
    // u = -2^-30: floor(u * w) = -1, which REPEAT maps to texel w - 1. u - floor(u) = 1 - 2^-30
    // is not a float (it rounds to 1), so a kernel that reduces u that way lands on texel 0.
    for (int width : {5, 64}) {
        const clr::Texture tex = random_texture(width, 2, 9);
        clr::TextureUpload upload = upload_of(tex, true);
        ReferenceTexture ref;
        ref.levels = reference_mip_chain(tex.width, tex.height, tex.rgba, true);
        ref.min_filter = ref.mag_filter = CLR_FILTER_NEAREST;
        TextureRecord record = upload.records[0];
        record.min_filter = record.mag_filter = CLR_FILTER_NEAREST;
        std::vector<SamplePoint> points;
        for (float u : {-std::ldexp(1.0f, -30), -std::ldexp(1.0f, -26), -std::ldexp(1.0f, -40)})
            for (float lod : {-1.0f, 2.0f}) points.push_back({u, 0.25f, lod});
        for (int lanes : kLaneCounts) {
            KernelSampler kernel("", lanes);
            SamplingComparison c;
            compare_samples(ref, points, kernel.sample(upload, record, points, sampler_filters_frame()),
                            sampling_tolerance(width, 2, true), "width " + std::to_string(width), c);
            INFO(lanes << " lanes: " << c.first);
            CHECK(c.mismatches == 0);
        }
    }
}

// ---- 8-bit data formats ---------------------------------------------------------------------------

TEST_CASE("8-bit data formats: per-pixel and vector filters give the same floats, within the oracle's bound",
          "[textures][sampling][formats]") {
    // Each channel set a material may read (scene/textures.h stores the smallest run holding it):
    // all four (RGBA8), the normal's RGB (RGBA8), one channel (R8) from R, G and A, two (RG8) from
    // R, G and B.
    const uint32_t channel_sets[] = {0xFu, 0x7u, 0x1u, 0x2u, 0x8u, 0x3u, 0x6u, 0xCu};
    const std::vector<float> lods(std::begin(kLods), std::end(kLods));
    std::vector<KernelSampler> kernels;
    for (int lanes : kLaneCounts) kernels.emplace_back("", lanes);
    for (const clr::Texture& tex : {random_texture(5, 3, 41), random_texture(64, 32, 42)}) {
        std::vector<SamplePoint> points = grid_points(tex.width, tex.height, lods);
        const double tolerance = sampling_tolerance(tex.width, tex.height, false);
        // The oracle's own chain and filters (host/oracle), which sample the 8-bit bytes in double.
        clr::ReferenceTexture oracle = clr::reference_texture(tex, false);
        size_t compared = 0, differing_lanes = 0, mismatches = 0, not_zero = 0;
        double max_error = 0.0;
        std::string first;
        for (uint32_t wrap_s : kWraps)
            for (uint32_t wrap_t : kWraps)
                for (uint32_t min_filter : kMinFilters)
                    for (uint32_t mag_filter : {CLR_FILTER_NEAREST, CLR_FILTER_LINEAR}) {
                        oracle.wrap_s = wrap_s;
                        oracle.wrap_t = wrap_t;
                        std::vector<glm::dvec4> want(points.size());
                        for (size_t i = 0; i < points.size(); ++i)
                            want[i] = clr::reference_sample(oracle, points[i].u, points[i].v, points[i].lod,
                                                            min_filter, mag_filter);
                        for (uint32_t channels : channel_sets) {
                            clr::TextureUpload upload = upload_of(tex, false, channels);
                            REQUIRE(upload.records.size() == 1);
                            TextureRecord record = upload.records[0];
                            REQUIRE(record.format != CLR_TEXELS_RGBA16);
                            record.wrap_s = wrap_s;
                            record.wrap_t = wrap_t;
                            record.min_filter = min_filter;
                            record.mag_filter = mag_filter;
                            const uint32_t count = record.format == CLR_TEXELS_R8    ? 1
                                                   : record.format == CLR_TEXELS_RG8 ? 2
                                                                                     : 4;
                            const uint32_t first_stored = count == 4 ? 0 : record.first_channel;
                            // Every channel read is stored.
                            for (uint32_t c = 0; c < 4; ++c)
                                if (channels >> c & 1u)
                                    REQUIRE((c >= first_stored && c < first_stored + count));
                            std::vector<std::vector<glm::vec4>> got;
                            for (KernelSampler& k : kernels)
                                got.push_back(k.sample(upload, record, points, sampler_filters_frame()));
                            for (size_t g = 1; g < got.size(); ++g)
                                for (size_t i = 0; i < points.size(); ++i)
                                    differing_lanes +=
                                        std::memcmp(&got[g][i], &got[0][i], sizeof(glm::vec4)) != 0;
                            for (size_t i = 0; i < points.size(); ++i)
                                for (uint32_t c = 0; c < 4; ++c) {
                                    const double v = got[0][i][int(c)];
                                    if (c < first_stored || c >= first_stored + count) {
                                        not_zero += v != 0.0;
                                        continue;
                                    }
                                    const double err = std::abs(v - want[i][int(c)]);
                                    ++compared;
                                    max_error = std::max(max_error, err);
                                    if (!(err <= tolerance) && mismatches++ == 0) {
                                        std::ostringstream o;
                                        o.precision(9);
                                        o << "channels " << channels << " wrap " << wrap_name(wrap_s) << "/"
                                          << wrap_name(wrap_t) << " min " << min_filter << " mag "
                                          << mag_filter << " at (" << points[i].u << ", " << points[i].v
                                          << ", " << points[i].lod << ") channel " << c << ": kernel " << v
                                          << ", oracle " << want[i][int(c)];
                                        first = o.str();
                                    }
                                }
                        }
                    }
        INFO(tex.name << ": " << compared << " channel samples, max error " << max_error << " (tolerance "
                      << tolerance << "); first mismatch: " << first);
        CHECK(mismatches == 0);
        CHECK(differing_lanes == 0);
        CHECK(not_zero == 0);
        CHECK(compared > points.size() * 9 * 6 * 2 * std::size(channel_sets));
    }
}

TEST_CASE("8-bit data texels: nearest at texel centres gives b / 255 of the oracle's level bytes",
          "[textures][sampling][formats]") {
    // The stored byte itself: level k's texel (x, y) at its centre, for every level, in R8 from G,
    // as b times the float nearest 1/255 (within 2^-24 b / 255 + half an ulp < 2^-23 of b / 255).
    const clr::Texture tex = random_texture(64, 32, 43);
    clr::TextureUpload upload = upload_of(tex, false, 0x2u);
    TextureRecord record = upload.records[0];
    REQUIRE(record.format == CLR_TEXELS_R8);
    record.min_filter = CLR_FILTER_NEAREST_MIPMAP_NEAREST;
    record.mag_filter = CLR_FILTER_NEAREST;
    const clr::ReferenceTexture oracle = clr::reference_texture(tex, false);
    std::vector<SamplePoint> points;
    std::vector<uint8_t> bytes;
    for (size_t k = 0; k < oracle.levels.size(); ++k) {
        const clr::ReferenceTexture::Level& level = oracle.levels[k];
        for (int y = 0; y < level.height; ++y)
            for (int x = 0; x < level.width; ++x) {
                // LOD k picks level k (ceil(k + 1/2) - 1 = k); level 0 at LOD 0 (magnification).
                points.push_back({float((x + 0.5) / level.width), float((y + 0.5) / level.height), float(k)});
                bytes.push_back(level.rgba[(size_t(y) * size_t(level.width) + size_t(x)) * 4 + 1]);
            }
    }
    for (int lanes : kLaneCounts) {
        KernelSampler kernel("", lanes);
        std::vector<glm::vec4> got = kernel.sample(upload, record, points, sampler_filters_frame());
        size_t wrong = 0;
        for (size_t i = 0; i < points.size(); ++i)
            wrong += got[i].y != float(bytes[i]) * (1.0f / 255.0f) ||
                     std::abs(double(got[i].y) - bytes[i] / 255.0) > std::ldexp(1.0, -23) ||
                     got[i].x != 0.0f || got[i].z != 0.0f || got[i].w != 0.0f;
        INFO(lanes << " lanes, " << points.size() << " texels");
        CHECK(wrong == 0);
    }
}

// ---- mip chains ----------------------------------------------------------------------------------

TEST_CASE("build_mip_chain matches an independent box filter, in linear light for sRGB",
          "[textures][mipmaps]") {
    struct Case {
        int width, height;
        std::vector<int> expected_sizes;  // width, height of each level, worked out by hand
    };
    const Case cases[] = {
        {5, 3, {5, 3, 2, 1, 1, 1}},
        {1, 1, {1, 1}},
        {64, 32, {64, 32, 32, 16, 16, 8, 8, 4, 4, 2, 2, 1, 1, 1}},
        {1, 7, {1, 7, 1, 3, 1, 1}},
        {6, 10, {6, 10, 3, 5, 1, 2, 1, 1}},
    };
    for (const Case& c : cases) {
        const clr::Texture tex = random_texture(c.width, c.height, uint32_t(100 + c.width * 7 + c.height));
        for (bool srgb : {true, false}) {
            INFO(tex.name << (srgb ? " sRGB" : " linear"));
            double closest_tie = 1.0;
            std::vector<ReferenceLevel> want =
                reference_mip_chain(tex.width, tex.height, tex.rgba, srgb, &closest_tie);
            // The seeds keep every sRGB average far from a rounding boundary, so one exact byte exists.
            REQUIRE(closest_tie > 1e-6);
            std::vector<clr::MipLevel> got = clr::build_mip_chain(tex, srgb);
            REQUIRE(got.size() * 2 == c.expected_sizes.size());
            REQUIRE(got.size() == want.size());
            for (size_t k = 0; k < got.size(); ++k) {
                INFO("level " << k);
                CHECK(got[k].width == c.expected_sizes[2 * k]);
                CHECK(got[k].height == c.expected_sizes[2 * k + 1]);
                CHECK(got[k].rgba == want[k].rgba);
            }
        }
    }
}

TEST_CASE("build_mip_chain: sRGB level bytes are exactly round(255 encode(mean)) for every average",
          "[textures][mipmaps]") {
    // 512 x 512 texels whose 2x2 blocks take byte quadruples from all over the range, so the
    // averages land everywhere, ties and near-ties included; the level-1 byte must be the exact
    // rounding of the encoded mean, computed here with the library-free double curve.
    clr::Texture tex;
    tex.name = "sweep";
    tex.width = tex.height = 512;
    tex.rgba.resize(size_t(512) * 512 * 4);
    uint32_t state = 12345;
    for (size_t i = 0; i < tex.rgba.size(); ++i) {
        state = state * 1664525u + 1013904223u;
        tex.rgba[i] = uint8_t(i % 7 == 0 ? (i / 4) % 256 : state >> 24);
    }
    const std::vector<clr::MipLevel> levels = clr::build_mip_chain(tex, true);
    REQUIRE(levels.size() >= 2);
    const clr::MipLevel& level1 = levels[1];
    size_t compared = 0;
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x)
            for (int c = 0; c < 3; ++c) {
                double sum = 0.0;
                for (int j = 0; j < 2; ++j)
                    for (int i = 0; i < 2; ++i)
                        sum += clr::srgb_decode(
                            tex.rgba[(size_t(2 * y + j) * 512 + size_t(2 * x + i)) * 4 + c] / 255.0);
                const double mean = sum / 4.0;
                const int expected = int(std::floor(clr::srgb_encode(mean) * 255.0 + 0.5));
                const int got = level1.rgba[(size_t(y) * 256 + size_t(x)) * 4 + size_t(c)];
                if (got != expected)
                    FAIL_CHECK("texel " << x << "," << y << " channel " << c << ": " << got
                                        << " != " << expected);
                ++compared;
            }
    CHECK(compared == size_t(256) * 256 * 3);
}

TEST_CASE("mip averages of black and white: sRGB in linear light, alpha and linear textures as integers",
          "[textures][mipmaps]") {
    // A 2x1 texture: black with alpha 0, white with alpha 255. Level 1 (1x1) averages the taps
    // (0,0) (1,0) (0,0) (1,0). sRGB: mean linear 0.5, encoded 1.055 * 0.5^(1/2.4) - 0.055 =
    // 0.73536, byte floor(187.52 + 0.5) = 188. Integer mean: (0 + 255 + 0 + 255 + 2) / 4 = 128.
    clr::Texture tex;
    tex.name = "black and white";
    tex.width = 2;
    tex.height = 1;
    tex.rgba = {0, 0, 0, 0, 255, 255, 255, 255};
    std::vector<clr::MipLevel> srgb = clr::build_mip_chain(tex, true);
    REQUIRE(srgb.size() == 2);
    CHECK(srgb[1].rgba == std::vector<uint8_t>{188, 188, 188, 128});
    std::vector<clr::MipLevel> linear = clr::build_mip_chain(tex, false);
    REQUIRE(linear.size() == 2);
    CHECK(linear[1].rgba == std::vector<uint8_t>{128, 128, 128, 128});
}

TEST_CASE("build_texture_upload lays out every level and maps the sampler state", "[textures][mipmaps]") {
    clr::Scene scene;
    scene.source = "upload test";
    scene.textures.push_back(random_texture(5, 3, 31));
    scene.textures.push_back(random_texture(8, 2, 32));
    scene.textures[0].wrap_s = clr::WrapMode::MirroredRepeat;
    scene.textures[0].wrap_t = clr::WrapMode::ClampToEdge;
    scene.textures[0].min_filter = clr::Filter::NearestMipmapLinear;
    scene.textures[0].mag_filter = clr::Filter::Nearest;
    scene.textures[1].min_filter = clr::Filter::LinearMipmapNearest;
    // Colour; data of every channel, of one (G), of two (R and G, B and A); colour again (its
    // channels do not matter).
    const std::vector<clr::TextureUse> uses = {{1, true, 0xFu},  {0, false, 0xFu}, {1, false, 0x2u},
                                               {0, false, 0x3u}, {1, false, 0xCu}, {0, true, 0x1u}};
    struct Stored {
        uint32_t format, first, count;
    };
    // The smallest run of channels holding those read (GL's R8 / RG8 / RGBA8 from that channel).
    const Stored stored[] = {{CLR_TEXELS_RGBA16, 0, 4}, {CLR_TEXELS_RGBA8, 0, 4}, {CLR_TEXELS_R8, 1, 1},
                             {CLR_TEXELS_RG8, 0, 2},    {CLR_TEXELS_RG8, 2, 2},   {CLR_TEXELS_RGBA16, 0, 4}};
    clr::TextureUpload upload = clr::build_texture_upload(scene, uses);
    REQUIRE(upload.records.size() == uses.size());
    size_t byte = 0;  // the records' levels must lie end to end, in order, each record 8-byte aligned
    for (size_t r = 0; r < uses.size(); ++r) {
        INFO("record " << r);
        const clr::Texture& tex = scene.textures[size_t(uses[r].texture)];
        const TextureRecord& rec = upload.records[r];
        const bool srgb = uses[r].srgb;
        std::vector<ReferenceLevel> chain = reference_mip_chain(tex.width, tex.height, tex.rgba, srgb);
        CHECK(rec.width == tex.width);
        CHECK(rec.height == tex.height);
        CHECK(rec.srgb == (srgb ? 1u : 0u));
        CHECK(rec.format == stored[r].format);
        if (stored[r].count < 4) CHECK(rec.first_channel == stored[r].first);
        const size_t texel_bytes = srgb ? 8 : stored[r].count;
        byte = (byte + 7) / 8 * 8;
        REQUIRE(rec.levels == chain.size());
        for (size_t k = 0; k < chain.size(); ++k) {
            INFO("level " << k);
            CHECK(size_t(rec.level_offset[k]) * texel_bytes == byte);
            const size_t texels = chain[k].rgba.size() / 4;
            REQUIRE(byte + texels * texel_bytes <= upload.texels.size());
            std::vector<uint8_t> want;
            for (size_t t = 0; t < texels; ++t)
                for (uint32_t c = 0; c < 4; ++c) {
                    const uint8_t b = chain[k].rgba[t * 4 + c];
                    if (srgb) {
                        // 16-bit linear, host byte order: sRGB colour bytes decoded exactly and
                        // rounded to 1/65535, alpha scaled by 65535 / 255 = 257.
                        const uint16_t v = c != 3
                                               ? uint16_t(std::floor(srgb_byte_to_linear(b) * 65535.0 + 0.5))
                                               : uint16_t(b * 257);
                        uint8_t two[2];
                        std::memcpy(two, &v, 2);
                        want.insert(want.end(), {two[0], two[1]});
                    } else if (c >= stored[r].first && c < stored[r].first + stored[r].count) {
                        want.push_back(b);  // the byte itself: b / 255, what the oracle samples
                    }
                }
            std::vector<uint8_t> got(upload.texels.begin() + std::ptrdiff_t(byte),
                                     upload.texels.begin() + std::ptrdiff_t(byte + want.size()));
            CHECK(got == want);
            byte += texels * texel_bytes;
        }
    }
    CHECK(upload.texels.size() == (byte + 7) / 8 * 8 + 8);  // the pair loads' padding
    CHECK(upload.records[1].wrap_s == CLR_WRAP_MIRROR);
    CHECK(upload.records[1].wrap_t == CLR_WRAP_CLAMP);
    CHECK(upload.records[1].min_filter == CLR_FILTER_NEAREST_MIPMAP_LINEAR);
    CHECK(upload.records[1].mag_filter == CLR_FILTER_NEAREST);
    CHECK(upload.records[0].wrap_s == CLR_WRAP_REPEAT);
    CHECK(upload.records[0].min_filter == CLR_FILTER_LINEAR_MIPMAP_NEAREST);
    CHECK(upload.records[0].mag_filter == CLR_FILTER_LINEAR);
}

// ---- level of detail on a grazing plane ---------------------------------------------------------

namespace {

// The synthetic checker (CONVENTIONS.md: 512 x 256, 32-texel cells, REPEAT) on the ground plane
// y = 0, uv = (x, -z) / 16: a cell is 1 x 2 world units.
constexpr double kUvPerWorld = 1.0 / 16.0;
constexpr double kPlaneHalfWidth = 200.0, kPlaneFar = 400.0, kPlaneNear = 0.25;

clr::Scene checker_plane_scene() {
    clr::Scene scene;
    scene.source = "checker plane";
    clr::Mesh mesh;
    const double xs[2] = {-kPlaneHalfWidth, kPlaneHalfWidth}, zs[2] = {-kPlaneNear, -kPlaneFar};
    for (double z : zs)
        for (double x : xs) {
            mesh.positions.emplace_back(float(x), 0.0f, float(z));
            mesh.texcoords.emplace_back(float(x * kUvPerWorld), float(-z * kUvPerWorld));
        }
    mesh.normals.assign(4, glm::vec3(0.0f, 1.0f, 0.0f));
    mesh.indices = {0, 1, 3, 0, 3, 2};  // counter-clockwise seen from above
    mesh.material = 0;
    clr::Material material;
    material.base_color_texture = 0;
    scene.materials.push_back(material);
    scene.meshes.push_back(mesh);
    scene.draws.push_back(clr::Draw{0, glm::mat4(1.0f)});
    scene.textures.push_back(clr::make_checker_texture());
    return scene;
}

// Where the ray through window point (wx, wy) meets the plane: uv, or false above the horizon
// and outside the plane.
bool plane_uv(const clr::View& view, int w, int h, double wx, double wy, glm::dvec2* uv) {
    glm::dvec3 origin, dir;
    ray_through(view, w, h, wx, wy, &origin, &dir);
    if (!(dir.y < 0.0)) return false;
    glm::dvec3 hit = origin + dir * (-origin.y / dir.y);
    if (std::abs(hit.x) > kPlaneHalfWidth - 5.0 || hit.z < -kPlaneFar + 5.0 || hit.z > -kPlaneNear)
        return false;
    *uv = glm::dvec2(hit.x * kUvPerWorld, -hit.z * kUvPerWorld);
    return true;
}

}  // namespace

TEST_CASE("a checkerboard plane at a grazing angle: LOD from the UV derivatives, blended levels",
          "[textures][lod]") {
    const int w = 160, h = 120;
    // Eye 1 above the plane, looking 10 degrees down: the bottom rows are magnified (LOD < -0.5),
    // the rows near the horizon reach LOD 6 and beyond, where every mip texel averages 2x2 cells.
    const double pitch = 10.0 * 3.14159265358979323846 / 180.0;
    const glm::vec3 eye(0.0f, 1.0f, 0.0f);
    const glm::vec3 target = eye + glm::vec3(0.0f, float(-std::sin(pitch)), float(-std::cos(pitch)));
    clr::View view = clr::make_look_at_view(eye, target, glm::vec3(0.0f, 1.0f, 0.0f), glm::radians(45.0f), w,
                                            h, 0.05f, 5000.0f);
    clr::Scene scene = checker_plane_scene();
    clr::RenderSettings settings;
    settings.light = clr::LightMode::Headlight;  // trilinear, whatever the sampler says
    Rendered r = render(scene, view, w, h, settings);

    ReferenceTexture ref;
    const clr::Texture& tex = scene.textures[0];
    ref.levels = reference_mip_chain(tex.width, tex.height, tex.rgba, true);
    // Headlight: L = -forward; N = +Y; roughness 1 gives ks = 0: colour = base * (0.1 + N.L).
    const double light = 0.1 + std::max(0.0, glm::dot(glm::dvec3(0, 1, 0), -glm::dvec3(view.forward)));
    const glm::dvec3 odd(srgb_byte_to_linear(40), srgb_byte_to_linear(90), srgb_byte_to_linear(200));
    const glm::dvec3 even(srgb_byte_to_linear(235), srgb_byte_to_linear(235), srgb_byte_to_linear(235));
    // Level 6 is uniform: one texel per 2x2 cells. Its byte is the encoded linear mean of the two
    // colours (CONVENTIONS.md), off the exact mean by at most half a code value.
    REQUIRE(ref.levels.size() == 10);
    const glm::dvec3 mip_average = glm::dvec3(texel_value(ref, ref.levels[6], 0, 0));
    for (int c = 0; c < 3; ++c) CHECK(mip_average[c] == Approx((odd[c] + even[c]) / 2).margin(0.004));

    int near_checked = 0, near_odd = 0, near_even = 0, mid_checked = 0, far_checked = 0;
    int near_bad = 0, mid_bad = 0, far_bad = 0;
    std::string first_bad;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            const double wx = px + 0.5, wy = py + 0.5;
            glm::dvec2 uv, uv_x, uv_y;
            // Central differences of the exact mapping give the derivatives at the pixel centre,
            // as the kernel's analytic ones (second-order error ~1e-7: far below the tolerances).
            const double step = 1e-3;
            glm::dvec2 a, b, c, d;
            if (!plane_uv(view, w, h, wx, wy, &uv) || !plane_uv(view, w, h, wx + step, wy, &a) ||
                !plane_uv(view, w, h, wx - step, wy, &b) || !plane_uv(view, w, h, wx, wy + step, &c) ||
                !plane_uv(view, w, h, wx, wy - step, &d))
                continue;
            uv_x = (a - b) / (2 * step);
            uv_y = (c - d) / (2 * step);
            const glm::dvec2 size(tex.width, tex.height);
            const double lod = std::log2(std::max(glm::length(uv_x * size), glm::length(uv_y * size)));
            const float* got = linear_at(r, w, h, px, py);
            auto report = [&](const char* what, glm::dvec3 want) {
                if (!first_bad.empty()) return;
                std::ostringstream o;
                o << what << " pixel (" << px << ", " << py << ") lod " << lod << ": got (" << got[0] << ", "
                  << got[1] << ", " << got[2] << "), want (" << want.x << ", " << want.y << ", " << want.z
                  << ")";
                first_bad = o.str();
            };
            if (lod < -0.5) {
                // Magnified cells: away from cell borders (1 texel), exactly one of the two colours.
                const double tx = uv.x * tex.width, ty = uv.y * tex.height;
                const double fx = tx / 32 - std::floor(tx / 32), fy = ty / 32 - std::floor(ty / 32);
                if (fx < 1.0 / 32 || fx > 31.0 / 32 || fy < 1.0 / 32 || fy > 31.0 / 32) continue;
                const bool is_odd = (int64_t(std::floor(tx / 32)) + int64_t(std::floor(ty / 32))) % 2 != 0;
                const glm::dvec3 want = (is_odd ? odd : even) * light;
                bool ok = true;
                for (int ch = 0; ch < 3; ++ch) ok &= std::abs(got[ch] - want[ch]) <= 1e-5;
                ++near_checked;
                (is_odd ? near_odd : near_even)++;
                if (!ok) {
                    ++near_bad;
                    report("near", want);
                }
            } else if (lod > 6.1) {
                // Only levels >= 6 contribute: the mip average, whatever the position.
                const glm::dvec3 want = mip_average * light;
                bool ok = true;
                for (int ch = 0; ch < 3; ++ch) ok &= std::abs(got[ch] - want[ch]) <= 1e-5;
                ++far_checked;
                if (!ok) {
                    ++far_bad;
                    report("far", want);
                }
            } else if (lod > 0.1 && lod < 5.9 && lod - std::floor(lod) > 0.1 && lod - std::floor(lod) < 0.9) {
                // Trilinear between floor(lod) and floor(lod) + 1: the colour lies between the two
                // levels' bilinear samples and equals their blend by frac(lod). Tolerance 2e-3: the
                // kernel interpolates UVs up to 25 in float (1e-3 texel at level 0, a fraction of a
                // cell edge's jump) and its LOD differs from this one by ~1e-5.
                const int k = int(std::floor(lod));
                const glm::dvec3 lo = glm::dvec3(sample_reference_level(ref, k, uv.x, uv.y, true)) * light;
                const glm::dvec3 hi =
                    glm::dvec3(sample_reference_level(ref, k + 1, uv.x, uv.y, true)) * light;
                const glm::dvec3 want = glm::dvec3(sample_reference(ref, uv.x, uv.y, lod)) * light;
                bool ok = true;
                for (int ch = 0; ch < 3; ++ch) {
                    ok &= got[ch] >= std::min(lo[ch], hi[ch]) - 2e-3 &&
                          got[ch] <= std::max(lo[ch], hi[ch]) + 2e-3;
                    ok &= std::abs(got[ch] - want[ch]) <= 2e-3;
                }
                ++mid_checked;
                if (!ok) {
                    ++mid_bad;
                    report("mid", want);
                }
            }
        }
    INFO("near " << near_checked << " (odd " << near_odd << ", even " << near_even << "), mid " << mid_checked
                 << ", far " << far_checked << "; first mismatch: " << first_bad);
    CHECK(near_bad == 0);
    CHECK(mid_bad == 0);
    CHECK(far_bad == 0);
    CHECK(near_odd > 200);
    CHECK(near_even > 200);
    CHECK(mid_checked > 1000);
    CHECK(far_checked > 200);
}

// ---- coordinates far outside [0, 1] -------------------------------------------------------------

namespace {

// A quad facing the camera with a random 5x3 texture and UVs offset by (du, dv) from
// (1/16 .. 25/16, 2/16 .. 21/16): every UV is a multiple of 1/16, exact in float even near 10^6.
clr::Scene offset_uv_scene(float du, float dv, clr::WrapMode wrap, clr::Filter min_filter,
                           clr::Filter mag_filter) {
    clr::Scene scene = triangles_scene({{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}}, {0, 1, 2, 0, 2, 3});
    scene.meshes[0].texcoords = {{du + 0.0625f, dv + 1.3125f},
                                 {du + 1.5625f, dv + 1.3125f},
                                 {du + 1.5625f, dv + 0.125f},
                                 {du + 0.0625f, dv + 0.125f}};
    scene.materials[0].base_color_texture = 0;
    clr::Texture tex = random_texture(5, 3, 77);
    tex.wrap_s = tex.wrap_t = wrap;
    tex.min_filter = min_filter;
    tex.mag_filter = mag_filter;
    scene.textures.push_back(tex);
    return scene;
}

}  // namespace

TEST_CASE("UVs near +-10^6 wrap exactly: the image of the same UVs near 0", "[textures][wrap]") {
    const int w = 48, h = 40;
    // The quad covers about 34 x 34 pixels for 7.5 x 3.6 texels: magnified, with the LOD < 0
    // everywhere, plus a minified case through a NEAREST_MIPMAP_LINEAR sampler on a small image.
    clr::View view =
        clr::make_look_at_view({0.3f, -0.2f, 3.0f}, {0, 0, 0}, {0, 1, 0}, glm::radians(45.0f), w, h);
    clr::RenderSettings settings;  // scene lighting: the sampler's own filters and wrap
    struct Case {
        clr::WrapMode wrap;
        clr::Filter min_filter, mag_filter;
    };
    const Case cases[] = {
        {clr::WrapMode::Repeat, clr::Filter::LinearMipmapLinear, clr::Filter::Linear},
        {clr::WrapMode::MirroredRepeat, clr::Filter::LinearMipmapLinear, clr::Filter::Linear},
        {clr::WrapMode::Repeat, clr::Filter::Nearest, clr::Filter::Nearest},
        {clr::WrapMode::MirroredRepeat, clr::Filter::NearestMipmapLinear, clr::Filter::Nearest}};
    for (const Case& c : cases) {
        INFO("wrap " << int(c.wrap) << " min " << int(c.min_filter));
        Rendered base =
            render(offset_uv_scene(0, 0, c.wrap, c.min_filter, c.mag_filter), view, w, h, settings);
        int covered = 0;
        for (uint64_t key : base.visibility) covered += triangle_of(key) != CLR_NO_TRIANGLE;
        REQUIRE(covered > 800);
        // An even offset is a whole number of periods of both REPEAT and MIRRORED_REPEAT, and the
        // kernels shift UVs by an even integer before interpolating: the very same floats remain,
        // so the images must be bit-identical.
        for (float offset : {1.0e6f, -1.0e6f}) {
            INFO("offset " << offset);
            Rendered far = render(offset_uv_scene(offset, -offset, c.wrap, c.min_filter, c.mag_filter), view,
                                  w, h, settings);
            CHECK(far.visibility == base.visibility);
            CHECK(far.rgba8 == base.rgba8);
            CHECK(far.color == base.color);
        }
        // (Linear filtering only: a nearest texel boundary would turn an ulp into a texel.)
        if (c.wrap != clr::WrapMode::Repeat || c.mag_filter != clr::Filter::Linear) continue;
        // An odd offset (10^6 + 1) is a whole number of REPEAT periods too, but leaves the
        // interpolated UVs one higher than the base: their float rounding (and the derivatives'
        // summation order) differ by ulps, so colours may move by a rounding step: at most 1 code.
        Rendered odd =
            render(offset_uv_scene(1000001.0f, 0, c.wrap, c.min_filter, c.mag_filter), view, w, h, settings);
        int worst = 0;
        for (size_t i = 0; i < odd.rgba8.size(); ++i)
            worst = std::max(worst, std::abs(int(odd.rgba8[i]) - int(base.rgba8[i])));
        CHECK(worst <= 1);
    }
}

// ---- an image used as colour and as data -------------------------------------------------------

namespace {

// A square at x0 .. x0 + 2 facing +Z, every slot's UVs set (each slot samples its own place).
clr::Mesh textured_square(float x0, int material) {
    clr::Mesh mesh;
    mesh.positions = {{x0, -1.0f, 0.0f}, {x0 + 2.0f, -1.0f, 0.0f}, {x0 + 2.0f, 1.0f, 0.0f}, {x0, 1.0f, 0.0f}};
    mesh.normals.assign(4, glm::vec3(0.0f, 0.0f, 1.0f));
    mesh.tangents.assign(4, glm::vec4(1.0f, 0.0f, 0.0f, 1.0f));
    mesh.texcoords = {{0.0f, 1.0f}, {1.0f, 1.0f}, {1.0f, 0.0f}, {0.0f, 0.0f}};
    mesh.emissive_texcoords = mesh.texcoords;
    mesh.roughness_texcoords = {{0.2f, 1.3f}, {1.7f, 1.1f}, {1.5f, -0.4f}, {0.1f, 0.0f}};
    mesh.normal_texcoords = {{0.1f, 0.9f}, {1.2f, 1.0f}, {0.9f, -0.1f}, {0.0f, 0.1f}};
    mesh.occlusion_texcoords = {{-0.5f, 2.0f}, {2.0f, 2.0f}, {2.0f, -0.5f}, {-0.5f, -0.5f}};
    mesh.indices = {0, 1, 2, 0, 2, 3};
    mesh.material = material;
    return mesh;
}

// Scene lighting (the data maps apply; no lights: the headlight) at a size that is not a multiple
// of a run of 8 or 16, smaller on the Oclgrind simulator.
clr::RenderSettings textured_squares_settings() {
    clr::RenderSettings settings;
    settings.light = clr::LightMode::Scene;
    settings.width = running_on_simulator() ? 29 : 83;
    settings.height = running_on_simulator() ? 21 : 61;
    return settings;
}

// Renders the squares tilted away (so they span magnified and minified texels) at shading widths
// 1, 8 and 16: each within the whole-scene bound of the oracle, the same visibility and the same
// 8-bit bytes at every width. `check` sees each renderer after its frame.
void check_squares_at_every_width(const clr::Scene& scene, clr::RenderSettings settings,
                                  const std::function<void(clr::Renderer&)>& check = {}) {
    const int w = settings.width, h = settings.height;
    const clr::View view = clr::make_look_at_view({0.3f, -3.2f, 2.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 1.0f},
                                                  glm::radians(50.0f), w, h, 0.05f, 50.0f);
    const clr::ReferenceFrame ref = clr::reference_render(scene, view, settings);
    std::vector<uint64_t> first_visibility;
    std::vector<uint8_t> first_codes;
    for (int width : {1, 8, 16}) {
        settings.shading_width = width;
        clr::Renderer renderer(test_device());
        renderer.load(scene, settings);
        renderer.render(view);
        const OracleComparison c = compare_with_oracle(renderer, ref, 1.5e-2);  // the whole-scene bound
        std::vector<uint64_t> visibility = renderer.read_visibility();
        std::vector<uint8_t> codes = renderer.read_rgba8();
        if (width == 1) {
            first_visibility = visibility;
            first_codes = codes;
        }
        if (check) check(renderer);
        INFO("shading width " << width << ": " << c.summary());
        CHECK(c.id_mismatches == 0);
        CHECK(c.color_mismatches == 0);
        CHECK(c.color_checked > size_t(w * h / 4));
        CHECK(c.nonfinite == 0);
        CHECK(visibility == first_visibility);
        CHECK(codes == first_codes);
    }
}

}  // namespace

TEST_CASE("images used as colour and as data: 16-bit and 8-bit records, the oracle's frame at every width",
          "[textures][formats][oracle]") {
    // Square 0: image 0 as base colour (sRGB colour), occlusion (R) and roughness (G): a 16-bit
    // record and an RG8 one. Square 1: image 1 as base colour and normal map (RGB: RGBA8), image 2
    // as occlusion (R8 of R), image 3 as roughness (R8 of G).
    clr::Scene scene;
    scene.source = "colour and data";
    clr::Material shared;
    shared.base_color_texture = 0;
    shared.occlusion_texture = 0;
    shared.occlusion_strength = 0.8f;
    shared.metallic_roughness_texture = 0;
    shared.roughness = 0.9f;
    clr::Material separate;
    separate.base_color_texture = 1;
    separate.normal_texture = 1;
    separate.occlusion_texture = 2;
    separate.metallic_roughness_texture = 3;
    separate.roughness = 0.7f;
    scene.materials = {shared, separate};
    scene.meshes = {textured_square(-2.1f, 0), textured_square(0.1f, 1)};
    scene.draws = {clr::Draw{0, glm::mat4(1.0f)}, clr::Draw{1, glm::mat4(1.0f)}};
    for (uint32_t t = 0; t < 4; ++t) {
        scene.textures.push_back(random_texture(16, 8 + 4 * int(t), 44 + t));
        scene.textures.back().min_filter = clr::Filter::LinearMipmapLinear;
    }

    const clr::RenderSettings settings = textured_squares_settings();
    clr::SceneFeatures features;
    features.textures = true;
    features.normal_maps = true;
    const clr::PackedScene packed = clr::pack_scene(scene, settings, features);
    const clr::TextureUpload upload = clr::build_texture_upload(scene, packed.texture_uses);
    REQUIRE(upload.records.size() == packed.texture_uses.size());
    struct Expected {
        int texture;
        bool srgb;
        uint32_t channels, format, first;
    };
    const Expected expected[] = {
        {0, true, 0xFu, CLR_TEXELS_RGBA16, 0},
        {0, false, clr::kChannelR | clr::kChannelG, CLR_TEXELS_RG8, 0},
        {1, true, 0xFu, CLR_TEXELS_RGBA16, 0},
        {1, false, clr::kChannelR | clr::kChannelG | clr::kChannelB, CLR_TEXELS_RGBA8, 0},
        {2, false, clr::kChannelR, CLR_TEXELS_R8, 0},
        {3, false, clr::kChannelG, CLR_TEXELS_R8, 1}};
    CHECK(packed.texture_uses.size() == std::size(expected));
    for (const Expected& e : expected) {
        INFO("texture " << e.texture << (e.srgb ? " as colour" : " as data"));
        auto use = std::find_if(
            packed.texture_uses.begin(), packed.texture_uses.end(),
            [&](const clr::TextureUse& u) { return u.texture == e.texture && u.srgb == e.srgb; });
        REQUIRE(use != packed.texture_uses.end());
        if (!e.srgb) CHECK(use->channels == e.channels);
        const TextureRecord& record = upload.records[size_t(use - packed.texture_uses.begin())];
        CHECK(record.format == e.format);
        if (e.format == CLR_TEXELS_R8 || e.format == CLR_TEXELS_RG8) CHECK(record.first_channel == e.first);
    }

    // What --stats reports as texel_bytes: every level of every record at its format's bytes a
    // texel (16-bit RGBA 8, RGBA8 4, RG8 2, R8 1), each record 8-byte aligned, and the 8 bytes of
    // padding the vector filters' pair loads may reach past the last texel.
    size_t want_texel_bytes = 0;
    for (const clr::TextureUse& u : packed.texture_uses) {
        const clr::Texture& tex = scene.textures[size_t(u.texture)];
        size_t texels = 0;
        for (const ReferenceLevel& level : reference_mip_chain(tex.width, tex.height, tex.rgba, u.srgb))
            texels += size_t(level.width) * size_t(level.height);
        const Expected* e = std::find_if(std::begin(expected), std::end(expected), [&](const Expected& x) {
            return x.texture == u.texture && x.srgb == u.srgb;
        });
        REQUIRE(e != std::end(expected));
        const size_t bytes = e->format == CLR_TEXELS_RGBA16  ? 8
                             : e->format == CLR_TEXELS_RGBA8 ? 4
                             : e->format == CLR_TEXELS_RG8   ? 2
                                                             : 1;
        want_texel_bytes = (want_texel_bytes + 7) / 8 * 8 + texels * bytes;
    }
    want_texel_bytes = (want_texel_bytes + 7) / 8 * 8 + 8;

    check_squares_at_every_width(scene, settings,
                                 [&](clr::Renderer& r) { CHECK(r.texel_bytes() == want_texel_bytes); });
}

TEST_CASE("sample groups: maps read at the places of another map of the same size, levels, wraps and filters",
          "[textures][sampling]") {
    // Two records of one size, a 16-bit colour one and an RG8 data one of other content: the
    // vector filters sampling the colour record at the data record's texel places give the floats
    // of sampling it alone, at every wrap and filter, 8 and 16 lanes. A record of another size as
    // the places must change them (the test can fail).
    const clr::Texture colour = random_texture(13, 6, 61), data = random_texture(13, 6, 62),
                       other = random_texture(11, 6, 63);
    const clr::TextureUpload colour_upload = upload_of(colour, true),
                             data_upload = upload_of(data, false, 0x6u),
                             other_upload = upload_of(other, true);
    REQUIRE(colour_upload.records[0].format == CLR_TEXELS_RGBA16);
    REQUIRE(data_upload.records[0].format == CLR_TEXELS_RG8);
    const std::vector<float> lods(std::begin(kLods), std::end(kLods));
    const std::vector<SamplePoint> points = grid_points(colour.width, colour.height, lods);
    for (int lanes : {8, 16}) {
        KernelSampler kernel("", lanes);
        size_t differing = 0, moved = 0, compared = 0;
        for (uint32_t wrap_s : kWraps)
            for (uint32_t wrap_t : kWraps)
                for (uint32_t min_filter : kMinFilters)
                    for (uint32_t mag_filter : {CLR_FILTER_NEAREST, CLR_FILTER_LINEAR}) {
                        auto with_sampler = [&](TextureRecord r) {
                            r.wrap_s = wrap_s;
                            r.wrap_t = wrap_t;
                            r.min_filter = min_filter;
                            r.mag_filter = mag_filter;
                            return r;
                        };
                        const TextureRecord record = with_sampler(colour_upload.records[0]),
                                            places = with_sampler(data_upload.records[0]),
                                            elsewhere = with_sampler(other_upload.records[0]);
                        const std::vector<glm::vec4> alone =
                            kernel.sample(colour_upload, record, points, sampler_filters_frame());
                        const std::vector<glm::vec4> shared =
                            kernel.sample(colour_upload, record, points, sampler_filters_frame(), &places);
                        const std::vector<glm::vec4> misplaced =
                            kernel.sample(colour_upload, record, points, sampler_filters_frame(), &elsewhere);
                        for (size_t i = 0; i < points.size(); ++i) {
                            ++compared;
                            differing += std::memcmp(&alone[i], &shared[i], sizeof(glm::vec4)) != 0;
                            moved += std::memcmp(&alone[i], &misplaced[i], sizeof(glm::vec4)) != 0;
                        }
                    }
        INFO(lanes << " lanes: " << differing << " of " << compared << " samples differ at shared places, "
                   << moved << " at another size's");
        CHECK(differing == 0);
        CHECK(moved > compared / 4);
    }
}

TEST_CASE(
    "sample groups: the maps of a material that sample the same texels, the oracle's frame at every width",
    "[textures][sampling][oracle]") {
    // Square 0: base colour, emissive and normal map on images of one size and sampler, all slots
    // with the same UVs (one channel), and occlusion on an image of that size that clamps, and
    // roughness on one of another size: those two sample alone. Square 1: the same material with
    // the normal map's UVs shifted: it leaves the group. UVs run outside [0, 1] so wraps matter.
    clr::Scene scene;
    scene.source = "sample groups";
    clr::Material material;
    material.base_color_texture = 0;
    material.emissive_texture = 1;
    material.emissive = glm::vec3(0.3f);
    material.normal_texture = 2;
    material.occlusion_texture = 3;
    material.occlusion_strength = 0.7f;
    material.metallic_roughness_texture = 4;
    material.roughness = 0.8f;
    scene.materials = {material};
    for (int square = 0; square < 2; ++square) {
        clr::Mesh mesh = textured_square(square == 0 ? -2.1f : 0.1f, 0);
        mesh.texcoords = {{-0.4f, 1.6f}, {1.7f, 1.5f}, {1.3f, -0.6f}, {-0.2f, -0.3f}};
        mesh.emissive_texcoords = mesh.roughness_texcoords = mesh.occlusion_texcoords =
            mesh.normal_texcoords = mesh.texcoords;
        if (square == 1)
            for (glm::vec2& uv : mesh.normal_texcoords) uv += glm::vec2(0.125f, 0.0f);
        scene.meshes.push_back(mesh);
        scene.draws.push_back(clr::Draw{square, glm::mat4(1.0f)});
    }
    for (uint32_t t = 0; t < 5; ++t) {
        scene.textures.push_back(random_texture(16, t == 4 ? 12 : 16, 70 + t));
        scene.textures.back().min_filter = clr::Filter::LinearMipmapLinear;
    }
    scene.textures[3].wrap_t = clr::WrapMode::ClampToEdge;

    const clr::RenderSettings settings = textured_squares_settings();
    clr::SceneFeatures features;
    features.textures = true;
    features.normal_maps = true;
    clr::PackedScene packed = clr::pack_scene(scene, settings, features);
    const clr::TextureUpload upload = clr::build_texture_upload(scene, packed.texture_uses);
    clr::assign_sample_groups(packed.materials, upload.records);
    REQUIRE(packed.materials.size() == 2);  // one record per channel layout
    size_t grouped_pairs = 0;
    for (const MaterialRecord& m : packed.materials) {
        const TextureSlot* slots[] = {&m.base_color_texture, &m.emissive_texture,
                                      &m.metallic_roughness_texture, &m.normal_texture, &m.occlusion_texture};
        for (int j = 0; j < 5; ++j)
            for (int k = j + 1; k < 5; ++k) {
                const TextureSlot &a = *slots[j], &b = *slots[k];
                REQUIRE(a.texture >= 0);
                const TextureRecord &x = upload.records[size_t(a.texture)],
                                    &y = upload.records[size_t(b.texture)];
                const bool same_places = a.channel == b.channel && x.width == y.width &&
                                         x.height == y.height && x.levels == y.levels &&
                                         x.wrap_s == y.wrap_s && x.wrap_t == y.wrap_t &&
                                         x.min_filter == y.min_filter && x.mag_filter == y.mag_filter;
                INFO("slots " << j << " and " << k << ", channels " << a.channel << " " << b.channel);
                CHECK((a.sample_group != 0 && a.sample_group == b.sample_group) == same_places);
                grouped_pairs += same_places;
            }
    }
    // Square 0: base colour, emissive, normal (3 pairs); square 1: base colour and emissive (1).
    CHECK(grouped_pairs == 4);

    check_squares_at_every_width(scene, settings);
}
