// reference_coverage.h: the oracle's stage 3, the coverage kernels' rules
// (kernels/rasterize_atomic.cl, kernels/rasterize_binned.cl): exact coverage, depth test in double.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "clraster_types.h"
#include "oracle/reference_lines.h"
#include "oracle/reference_setup_triangles.h"

namespace clr {

enum ReferenceUncertainty : uint8_t {
    kUncertainDepth = 1,  // two candidates (or one and the far plane) within their depth bounds
    kUncertainEdge = 2,   // within the position bound of a clipped edge: coverage itself may differ
    kUncertainAlpha = 4,  // an alpha-tested fragment within its error bound of the cutoff
};

struct ReferenceVisibility {
    int width = 0, height = 0;
    std::vector<uint32_t> triangle;  // window rows (row 0 = bottom); CLR_NO_TRIANGLE where empty
    std::vector<double> depth;       // window depth of the winner, 1 where empty
    std::vector<uint32_t> coverage;  // triangles passing the edge test, whatever their depth
    std::vector<uint8_t> uncertain;  // ReferenceUncertainty bits
};

// An alpha-tested (CLR_TRI_ALPHA_TEST) fragment's fate: kept, discarded, or uncertain (its alpha
// lies within its error bound of the cutoff).
enum class AlphaTest { Keep, Discard, Uncertain };
using AlphaTestFunction = std::function<AlphaTest(uint32_t triangle, int px, int py)>;

// The opaque pass: depth test GL_LESS against 1.0, ties to the lower primitive index, in double;
// BLEND triangles are left out (but counted in `coverage`), alpha-tested fragments asked of
// alpha_test (every one kept when it is empty). `lines`: the segments and points, whose ids are
// slots of `triangles` (culled there), competing by the same test (not counted in `coverage`).
ReferenceVisibility reference_coverage(const std::vector<ReferenceTriangle>& triangles, int width, int height,
                                       const AlphaTestFunction& alpha_test = {},
                                       const std::vector<ReferenceLine>& lines = {});

// The rasterizer stage on its own, given TriSetup records as its input buffer: the exact edge test
// at every pixel centre of each bounding box, and the record's float depth plane evaluated the way
// the stage defines it (z_ref + (dx z_dx + dy z_dy), float32, clamped at 0, kept when < 1), packed
// as (depth bits << 32 | index) and resolved by minimum; BLEND triangles left out (the count
// includes them). Bit-exact by definition. No alpha test: records must not ask for one.
std::vector<uint64_t> reference_rasterize_setups(const std::vector<TriSetup>& setups, int width, int height);
std::vector<uint32_t> reference_count_coverage(const std::vector<TriSetup>& setups, int width, int height);

}  // namespace clr
