// rasterize_binned.cpp: launches kernels/rasterize_binned.cl: triangles binned to 8x8 tiles
// (count, scan, scatter), then one work-item per tile resolves its pixels' depth privately; only the
// tiles of the shaded rectangle.
#include <algorithm>
#include <cstring>

#include "common/error.h"
#include "pipeline/pipeline.h"

namespace clr {

namespace {

// Chunks of triangles binned by one work-item each: four per compute unit spread the work over
// the device's threads; bin_counts (chunks x tiles, cleared every frame) stays within 64 MiB.
uint32_t chunk_count(uint32_t tiles, uint32_t triangles, uint32_t compute_units) {
    uint32_t by_memory = std::max<uint32_t>(1, (16u << 20) / std::max<uint32_t>(tiles, 1));
    return std::max<uint32_t>(
        1, std::min({std::max<uint32_t>(compute_units, 1) * 4, 256u, by_memory, triangles}));
}

// Bands of tile rows per chunk: enough work-items for a few huge triangles to spread over the
// device (each (chunk, band) rereads the chunk's triangle boxes, so many triangles get one band).
uint32_t band_count(uint32_t tiles_y, uint32_t chunk_triangles) {
    return std::max<uint32_t>(1, std::min({tiles_y, 32u, 2048u / std::max<uint32_t>(chunk_triangles, 1)}));
}

// One (chunk, band) per work-group, so they spread over the compute units however few they are.
cl::Event launch_chunks(Pipeline& p, cl::Kernel& kernel) {
    cl::Event event;
    p.queue.enqueueNDRangeKernel(kernel, cl::NullRange,
                                 cl::NDRange(p.bin_grid_params.chunks, p.bin_grid_params.bands),
                                 cl::NDRange(1, 1), nullptr, &event);
    note_launch(p, kernel, event);
    return event;
}

void write_bin_grid(Pipeline& p) {
    p.queue.enqueueWriteBuffer(p.bin_grid, CL_FALSE, 0, sizeof(BinGrid), &p.bin_grid_params);
}

}  // namespace

void prepare_binned_coverage(Pipeline& p) {
    BinGrid g{};
    // The tiles of the shaded rectangle: the frame's triangles cover no pixel outside it, and
    // shading reads no key there (one tile when the rectangle is empty).
    int x0 = 0, y0 = 0, x1 = int(p.params.width) - 1, y1 = int(p.params.height) - 1;
    if (!p.shade_whole_frame) {
        const Pipeline::PixelRect& r = p.shaded;
        const bool empty = r.x1 < r.x0 || r.y1 < r.y0;
        x0 = empty ? 0 : r.x0;
        y0 = empty ? 0 : r.y0;
        x1 = empty ? 0 : r.x1;
        y1 = empty ? 0 : r.y1;
    }
    g.origin_x = uint32_t(x0 >> CLR_TILE_SHIFT);
    g.origin_y = uint32_t(y0 >> CLR_TILE_SHIFT);
    g.tiles_x = uint32_t(x1 >> CLR_TILE_SHIFT) + 1 - g.origin_x;
    g.tiles_y = uint32_t(y1 >> CLR_TILE_SHIFT) + 1 - g.origin_y;
    const uint32_t tiles = g.tiles_x * g.tiles_y, triangles = std::max<uint32_t>(p.params.triangle_count, 1);
    g.chunks = chunk_count(tiles, triangles, p.device.compute_units);
    g.chunk_triangles = (triangles + g.chunks - 1) / g.chunks;
    g.bands = band_count(g.tiles_y, g.chunk_triangles);
    // First guess: every triangle in two tiles plus four full-screen layers; grown on overflow.
    const uint64_t guess = std::max<uint64_t>(uint64_t(triangles) * 2 + uint64_t(tiles) * 4, 1024);
    g.capacity = uint32_t(std::min<uint64_t>(std::max<uint64_t>(guess, p.bins_wanted),
                                             std::min<uint64_t>(p.device.max_alloc_bytes / 4, 0xFFFFFFF0u)));
    if (!p.bin_grid()) p.bin_grid = make_buffer(p, CL_MEM_READ_ONLY, sizeof(BinGrid), "bin grid");
    if (size_t(tiles) * g.chunks > p.bin_count_capacity) {
        p.bin_counts = make_buffer(p, CL_MEM_READ_WRITE, size_t(tiles) * g.chunks * 4, "bin counts");
        p.bin_count_capacity = size_t(tiles) * g.chunks;
    }
    if (tiles > p.tile_capacity) {
        p.tile_totals = make_buffer(p, CL_MEM_READ_WRITE, size_t(tiles) * 4, "tile totals");
        p.tile_offsets = make_buffer(p, CL_MEM_READ_WRITE, (size_t(tiles) + 1) * 4, "tile offsets");
        p.tile_capacity = tiles;
    }
    if (g.capacity > p.bins_allocated) {
        p.bins = make_buffer(p, CL_MEM_READ_WRITE, size_t(g.capacity) * 4, "triangle bins");
        p.bins_allocated = g.capacity;
    }
    g.capacity = p.bins_allocated;
    if (std::memcmp(&g, &p.bin_grid_params, sizeof g) != 0) {
        p.bin_grid_params = g;
        write_bin_grid(p);
    }
}

std::vector<cl::Event> enqueue_binned_coverage(Pipeline& p) {
    prepare_binned_coverage(p);  // allocates only when the frame outgrows what is there
    const BinGrid& g = p.bin_grid_params;
    const size_t tiles = size_t(g.tiles_x) * g.tiles_y;
    std::vector<cl::Event> events;

    // The keys the last frame's grid wrote and this one does not: empty again (all of them
    // outside the grid for a buffer in an unknown state), so every key outside the grid is empty.
    using Rect = Pipeline::PixelRect;
    const Rect grid{int(g.origin_x) * CLR_TILE_SIZE, int(g.origin_y) * CLR_TILE_SIZE,
                    std::min(int(g.origin_x + g.tiles_x) * CLR_TILE_SIZE, int(p.params.width)) - 1,
                    std::min(int(g.origin_y + g.tiles_y) * CLR_TILE_SIZE, int(p.params.height)) - 1};
    const Rect todo = p.keys_outside_grid_empty
                          ? p.keys_grid
                          : Rect{0, 0, int(p.params.width) - 1, int(p.params.height) - 1};
    const bool todo_in_grid =
        todo.x0 >= grid.x0 && todo.x1 <= grid.x1 && todo.y0 >= grid.y0 && todo.y1 <= grid.y1;
    if (!todo_in_grid && todo.x0 <= todo.x1 && todo.y0 <= todo.y1) {
        cl::Kernel& clear = p.clear_keys_outside_grid;
        set_args(clear, 0, p.frame, p.bin_grid, p.visibility);
        events.push_back(launch_pixels(p, clear, size_t(todo.x1 - todo.x0 + 1), size_t(todo.y1 - todo.y0 + 1),
                                       size_t(todo.x0), size_t(todo.y0)));
    }
    p.keys_outside_grid_empty = true;
    p.keys_grid = grid;

    cl::Kernel& count = p.count_bins;  // clears bin_counts itself: no fill command
    set_args(count, 0, p.tri_setup, p.tri_bounds, p.frame, p.bin_grid, p.bin_counts);
    events.push_back(launch_chunks(p, count));

    cl::Kernel& chunks = p.scan_bin_chunks;
    set_args(chunks, 0, p.bin_grid, p.bin_counts, p.tile_totals);
    events.push_back(launch_1d(p, chunks, tiles, false));

    cl::Kernel& scan = p.scan_tiles;
    const size_t group = std::min<size_t>(256, p.kernel_group_limit(scan));
    set_args(scan, 0, p.bin_grid, p.tile_totals, p.tile_offsets, cl::Local(group * sizeof(cl_ulong)));
    events.emplace_back();
    p.queue.enqueueNDRangeKernel(scan, cl::NullRange, cl::NDRange(group), cl::NDRange(group), nullptr,
                                 &events.back());
    note_launch(p, scan, events.back());

    cl::Kernel& scatter = p.scatter_bins;
    set_args(scatter, 0, p.tri_setup, p.tri_bounds, p.frame, p.bin_grid, p.bin_counts, p.tile_offsets,
             p.bins);
    events.push_back(launch_chunks(p, scatter));

    cl::Kernel& raster = p.rasterize_tiles;
    set_args(raster, set_surface_args(p, raster), p.bin_grid, p.tile_offsets, p.bins, p.visibility);
    events.push_back(launch_1d(p, raster, tiles, true));

    if (p.device.int64_atomics) {
        cl::Kernel& small = p.rasterize_small_triangles;
        set_args(small, set_surface_args(p, small), p.tri_bounds, p.visibility);
        events.push_back(launch_1d(p, small, p.params.triangle_count, false));
    }

    // The frame's bin entries, read with the frame (no wait): binned_coverage_complete checks it.
    p.queue.enqueueReadBuffer(p.tile_offsets, CL_FALSE, tiles * 4, 4, &p.bin_entries);
    return events;
}

bool binned_coverage_complete(Pipeline& p) {
    if (p.coverage_path != CoveragePath::Binned || p.bin_entries <= p.bin_grid_params.capacity) return true;
    const uint64_t want = uint64_t(p.bin_entries) + p.bin_entries / 4;
    const uint64_t limit = std::min<uint64_t>(p.device.max_alloc_bytes / 4, 0xFFFFFFF0u);
    if (p.bin_entries >= limit)
        throw Error("triangle bins: the frame needs " + std::to_string(p.bin_entries) + " bin entries, but " +
                    p.device.device_name + " allows at most " + std::to_string(limit) +
                    " in one buffer (use --coverage atomic)");
    p.bins_wanted = uint32_t(std::min(want, limit));
    prepare_binned_coverage(p);
    return false;
}

}  // namespace clr
