// reference_renderer.h: the oracle. A plain host-side renderer that implements the pipeline's
// rules (kernels/*.cl, CONVENTIONS.md) independently, written for clarity rather than speed, so
// tests and the accuracy report can check clraster against it.
//
// What "the same rules" means, since the kernels compute in float32:
//   - The vertex transform and the viewport transform with snapping are DEFINED as float32
//     operations in a stated order (the build uses -ffp-contract=off), so the oracle performs the
//     same float operations: transformed vertices and the snapped vertices of unclipped
//     triangles match the kernels bit for bit.
//   - Everything after snapping is exact integer arithmetic (edge functions, the top-left rule,
//     areas, bounding boxes) or double precision (clipping, depth planes, perspective-correct
//     barycentrics, shading).
//   - Where float32 and double can legitimately disagree, the oracle says where and by how much:
//     depth values carry a derived error bound (pixels where two surfaces lie within it are
//     "uncertain"), and near-plane / guard-band clip vertices carry a derived position bound
//     (pixels that close to a clipped edge are "uncertain"). Every other pixel must match exactly.
#pragma once

#include "clraster_types.h"
#include "scene/camera.h"
#include "scene/scene.h"
#include "settings/render_settings.h"

// One header per stage, beside its kernels: each states that stage's promise.
#include "oracle/reference_coverage.h"
#include "oracle/reference_frame_buffer.h"
#include "oracle/reference_lines.h"
#include "oracle/reference_setup_triangles.h"
#include "oracle/reference_shading.h"
#include "oracle/reference_texture_sampling.h"
#include "oracle/reference_vertex_transform.h"

namespace clr {

// The whole frame.

struct ReferenceFrame {
    int width = 0, height = 0;
    std::vector<ReferenceTriangle> triangles;  // numbered as the pipeline numbers them
    std::vector<ReferenceLine> lines;          // segments and points (their ids are slots of `triangles`)
    ReferenceVisibility visibility;            // the opaque pass
    std::vector<glm::dvec3> color;             // linear, window rows (row 0 = bottom), background where empty
    std::vector<uint32_t> blend_list;          // BLEND triangles, back to front, composited over `color`
    ReferenceShadingState shading;             // what `color` was shaded from, transformed vertices included
};

// Renders `scene` as Renderer::load + render would with these settings: draws in order (meshes
// without indices skipped), triangles in index order, the same materials, texture slots, lights
// and camera.
ReferenceFrame reference_render(const Scene& scene, const View& view, const RenderSettings& settings);

}  // namespace clr
