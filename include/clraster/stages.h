// stages.h: single pipeline stages on inputs the caller gives, for kernel-level tests: each runs
// the same kernel the renderer runs, on a device of its own, and returns what the kernel wrote.
//
//   clraster::StageRunner stages("pthread");
//   auto vertices = stages.vertex_transform(positions, normals, {draw}, view_proj);
//   auto setups = stages.setup_triangles(vertices.clip, indices, {setup_draw}, 64, 64);
//   auto frame = stages.coverage(setups, 64, 64);   // frame.visibility: keys in window rows
//
// Matrices are column-major float[16] (OpenGL's layout), positions x, y, z per vertex.
#pragma once

#include "clraster/clraster.h"

namespace clraster {

// One draw of the vertex transform: object -> world of `vertex_count` vertices from `first_vertex`
// (normals by the inverse transpose of its 3x3 part, computed here as the renderer does).
struct TransformDraw {
    std::array<float, 16> world{{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}};
    uint32_t first_vertex = 0, vertex_count = 0;
};

struct TransformedVertices {
    std::vector<float> clip;    // x, y, z, w per vertex, draws end to end in draw order
    std::vector<float> world;   // x, y, z
    std::vector<float> normal;  // x, y, z, as transformed (not normalised)
};

// One draw of triangle setup: its triangles are indices[first_index ...] (three per triangle,
// relative to first_vertex in the clip array), written from setup record first_triangle on.
struct SetupDraw {
    uint32_t first_vertex = 0, vertex_count = 0;
    uint32_t first_index = 0;
    uint32_t first_triangle = 0, triangle_count = 0;
    bool double_sided = false;  // back faces drawn (kTriangleBackFace) instead of culled
    bool mirrored = false;      // det(world) < 0: front faces are clockwise
};

enum class CoveragePath {
    Auto,      // as the renderer chooses for the device (binned on CPUs)
    Atomic,    // 64-bit atomic min per fragment (the 32-bit two-pass one without int64 atomics)
    Atomic32,  // two passes of 32-bit atomics
    Binned,    // triangles binned to 8 x 8 tiles, each tile resolved privately
};

// The coverage stage's buffers, width x height, window rows (row 0 at the bottom).
struct CoverageBuffers {
    int width = 0, height = 0;
    std::vector<uint64_t> visibility;  // keys (kEmptyKey where no triangle)
    std::vector<uint32_t> coverage;    // triangles passing the edge test, whatever their depth
};

class CLRASTER_API StageRunner {
  public:
    // Device as for Renderer. Builds the general program (every feature decided at run time).
    explicit StageRunner(const std::string& device = "");
    StageRunner(StageRunner&&) noexcept;
    StageRunner& operator=(StageRunner&&) noexcept;
    ~StageRunner();

    const Device& device() const;

    // positions and normals: 3 floats per source vertex; every draw's range must lie inside.
    TransformedVertices vertex_transform(const std::vector<float>& positions,
                                         const std::vector<float>& normals,
                                         const std::vector<TransformDraw>& draws,
                                         const std::array<float, 16>& view_proj);

    // clip: x, y, z, w per vertex (vertex_transform's output); one record per triangle of every
    // draw, culled ones included (kTriangleCulled), for a width x height viewport.
    std::vector<TriangleSetup> setup_triangles(const std::vector<float>& clip,
                                               const std::vector<uint32_t>& indices,
                                               const std::vector<SetupDraw>& draws, int width, int height);

    // Rasterizes setup records (setup_triangles' output, or records made by hand) into the
    // visibility buffer, and counts coverage. Records drawn must have their pixel box inside the
    // viewport and no kTriangleAlphaTest (no textures here); kTriangleBlend ones are counted but
    // left out of the visibility buffer, as in a frame.
    CoverageBuffers coverage(const std::vector<TriangleSetup>& setups, int width, int height,
                             CoveragePath path = CoveragePath::Auto);

    struct Impl;

  private:
    std::unique_ptr<Impl> impl_;
};

}  // namespace clraster
