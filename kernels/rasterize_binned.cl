/* rasterize_binned.cl: stage 3, the coverage path for CPUs (after llvmpipe and Laine & Karras,
 * HPG 2011). The front end bins triangles to 8x8-pixel tiles; the back end gives each tile to one
 * work-item, which resolves depth for its 64 pixels in private memory with 8-wide vectors (one
 * pixel row per vector) and writes each pixel once: no atomics, no visibility clear.
 *
 * The grid is the tiles of the rectangle the frame shades (Renderer::choose_shaded_rect), or of
 * the whole frame: tiles no triangle can reach are neither binned nor written. The keys outside
 * the grid stay empty from frame to frame; clear_keys_outside_grid empties only those the last
 * frame's grid wrote, so a frame of the same view clears nothing.
 *
 *   count_bins       one work-item per (chunk of triangles, band of tile rows) clears its part of
 *                    bin_counts and counts, per tile, the triangles of its chunk that may cover a
 *                    pixel of the tile (bin_counts[chunk * tiles + tile]: each chunk owns one
 *                    contiguous row, each band one part of it)
 *   scan_bin_chunks  per tile: chunk counts -> offsets within the tile's bin, and the tile total
 *   scan_tiles       one work-group: tile totals -> tile offsets (exclusive scan; the last
 *                    entry is the number of bin entries of the frame)
 *   scatter_bins     each (chunk, band) writes its triangle indices to the offsets it counted
 *   rasterize_tiles  one work-item per tile walks its bin
 *   rasterize_small_triangles  (with 64-bit atomics) triangles of at most 4x4 pixels, left out of
 *                    the bins, each with a few atomic mins on top of the tiles' result
 *   clear_keys_outside_grid  CLR_EMPTY_KEY in the pixels the last frame's grid covered and this
 *                    one does not
 *
 * Counting and scattering visit the same (triangle, tile) pairs in the same order, so every bin
 * lists its triangles in ascending index order whatever the device, and no triangle is dropped:
 * when the bins outgrow bin_grid->capacity, scatter writes nothing, rasterize_tiles writes empty
 * tiles, and the host grows the buffer and runs the frame again. The visibility
 * buffer is the same minimum over the same keys as rasterize_atomic's, so both paths give
 * bit-identical results (tests/test_binned_coverage.cpp). */

long edge_min_over(__global const TriSetup* s, int e, int x0, int x1, int y0, int y1) {
    int x = s->edge_a[e] > 0 ? x0 : x1, y = s->edge_b[e] > 0 ? y0 : y1;
    return EDGE_FUNCTION(*s, e, x, y);
}

/* Pixels of tile (tx, ty) inside the triangle's bounding box: [*x0, *x1] x [*y0, *y1]. */
void tile_box(__global const TriSetup* s, int tx, int ty, int* x0, int* x1, int* y0, int* y1) {
    *x0 = max(tx * CLR_TILE_SIZE, s->min_x);
    *x1 = min(tx * CLR_TILE_SIZE + CLR_TILE_SIZE - 1, s->max_x);
    *y0 = max(ty * CLR_TILE_SIZE, s->min_y);
    *y1 = min(ty * CLR_TILE_SIZE + CLR_TILE_SIZE - 1, s->max_y);
}

/* Hierarchical accept: every pixel centre of the tile within the bounding box is covered. */
bool tile_fully_covered(__global const TriSetup* s, int tx, int ty) {
    int x0, x1, y0, y1;
    tile_box(s, tx, ty, &x0, &x1, &y0, &y1);
    for (int e = 0; e < 4; ++e)
        if (edge_min_over(s, e, x0, x1, y0, y1) < 0) return false;
    return true;
}

/* The triangles of chunk `chunk`: [*first, *end). */
void chunk_triangles(__constant BinGrid* grid, __constant FrameParams* frame, uint chunk, uint* first,
                     uint* end) {
    *first = min(chunk * grid->chunk_triangles, frame->triangle_count);
    *end = min(*first + grid->chunk_triangles, frame->triangle_count);
}

/* The tile rows (screen tile coordinates, inclusive) that band `band` of the grid bins: the
 * grid's rows split into grid->bands contiguous parts, so work-item (chunk, band) owns the
 * (chunk, tile) counters of its rows alone. */
int2 band_rows(__constant BinGrid* grid, uint band) {
    int per_band = (int)((grid->tiles_y + grid->bands - 1) / grid->bands);
    int first = (int)grid->origin_y + (int)band * per_band;
    return (int2)(first, min(first + per_band, (int)(grid->origin_y + grid->tiles_y)) - 1);
}

/* Is a (non-empty) pixel box small enough for rasterize_small_triangles instead of the bins? */
bool small_triangle(int4 box) {
#ifdef CLR_HAVE_INT64_ATOMICS
    return box.z - box.x < CLR_SMALL_TRIANGLE && box.w - box.y < CLR_SMALL_TRIANGLE;
#else
    return false;
#endif
}

/* Does a pixel box lie in one tile? */
bool in_one_tile(int4 box) {
    return (box.x >> CLR_TILE_SHIFT) == (box.z >> CLR_TILE_SHIFT) &&
           (box.y >> CLR_TILE_SHIFT) == (box.w >> CLR_TILE_SHIFT);
}

/* The tiles of tile row ty that triangle t (pixel box `box`) may cover, clamped to the grid's
 * columns: [span.x, span.y], empty when span.x > span.y. A tile is kept unless some edge is
 * negative at every pixel centre of the tile within the box (a hierarchical reject), found per
 * row in closed form. Over a row, the corner where edge e is largest moves monotonically
 * with tx (it is the tile's right end, clamped to the box, when edge_a > 0, its left end when
 * edge_a < 0), so each edge keeps a suffix or a prefix of the row: its end is the tile of the
 * edge's first (last) non-negative pixel, found by integer division as covered_span does. Exact:
 * a row of a huge triangle costs a few operations, not one test per tile. Most triangles of a
 * dense mesh lie in one tile and never read their 112-byte setup here. */
int2 tile_span(__global const TriSetup* tri_setup, uint t, int4 box, int ty, __constant BinGrid* grid) {
    int first_col = (int)grid->origin_x, last_col = (int)(grid->origin_x + grid->tiles_x) - 1;
    long lo = max(box.x >> CLR_TILE_SHIFT, first_col), hi = min(box.z >> CLR_TILE_SHIFT, last_col);
    if (in_one_tile(box) || lo > hi) return (int2)((int)lo, (int)hi);
    __global const TriSetup* s = &tri_setup[t];
    int y0 = max(ty * CLR_TILE_SIZE, s->min_y), y1 = min(ty * CLR_TILE_SIZE + CLR_TILE_SIZE - 1, s->max_y);
    for (int e = 0; e < 4 && lo <= hi; ++e) {
        long step = 256L * (long)s->edge_a[e];
        long e0 = EDGE_FUNCTION(*s, e, s->min_x, s->edge_b[e] > 0 ? y1 : y0);
        if (step > 0) {
            /* First pixel x >= min_x where the edge is non-negative; none beyond max_x. */
            long first_x = e0 >= 0 ? (long)s->min_x : (long)s->min_x + (-e0 + step - 1) / step;
            if (first_x > s->max_x) return (int2)(1, 0);
            lo = max(lo, first_x >> CLR_TILE_SHIFT);
        } else if (step < 0) {
            if (e0 < 0) return (int2)(1, 0); /* negative from min_x on */
            hi = min(hi, ((long)s->min_x + e0 / (-step)) >> CLR_TILE_SHIFT);
        } else if (e0 < 0) {
            return (int2)(1, 0);
        }
    }
    return (int2)((int)lo, (int)hi);
}

/* One work-item per (chunk, band): clears the chunk's counters of the band's tiles and counts,
 * per tile, the triangles of its chunk that may cover a pixel of the tile. Bands give a few huge
 * triangles parallelism over tiles; each (chunk, tile) counter still has one owner. */
__kernel void count_bins(__global const TriSetup* tri_setup, __global const int4* tri_bounds,
                         __constant FrameParams* frame, __constant BinGrid* grid, __global uint* bin_counts) {
    uint chunk = get_global_id(0), band = get_global_id(1), first, end, tiles = grid->tiles_x * grid->tiles_y;
    if (chunk >= grid->chunks || band >= grid->bands) return;
    int2 rows = band_rows(grid, band);
    int ox = (int)grid->origin_x, oy = (int)grid->origin_y, tiles_x = (int)grid->tiles_x;
    /* The chunk's own row of counters, the band's part cleared here rather than by a fill. */
    __global uint* counts = bin_counts + (size_t)chunk * tiles;
    for (int tile = (rows.x - oy) * tiles_x, last = (rows.y + 1 - oy) * tiles_x; tile < last; ++tile)
        counts[tile] = 0;
    chunk_triangles(grid, frame, chunk, &first, &end);
    for (uint t = first; t < end; ++t) {
        int4 box = tri_bounds[t];
        if (box.x > box.z || small_triangle(box)) continue; /* culled, blended or small */
        for (int ty = max(box.y >> CLR_TILE_SHIFT, rows.x), ty_end = min(box.w >> CLR_TILE_SHIFT, rows.y);
             ty <= ty_end; ++ty) {
            int2 span = tile_span(tri_setup, t, box, ty, grid);
            int base = (ty - oy) * tiles_x - ox;
            for (int tx = span.x; tx <= span.y; ++tx) ++counts[base + tx];
        }
    }
}

/* Per tile: each chunk's count becomes its offset within the tile's bin (chunks in order). */
__kernel void scan_bin_chunks(__constant BinGrid* grid, __global uint* bin_counts,
                              __global uint* tile_totals) {
    uint tile = get_global_id(0), tiles = grid->tiles_x * grid->tiles_y;
    if (tile >= tiles) return;
    /* Neighbouring work-items read neighbouring counts of each chunk's row. */
    __global uint* counts = bin_counts + tile;
    uint sum = 0;
    for (uint c = 0; c < grid->chunks; ++c) {
        uint n = counts[(size_t)c * tiles];
        counts[(size_t)c * tiles] = sum;
        sum += n;
    }
    tile_totals[tile] = sum;
}

/* Exclusive scan of the tile totals by one work-group: each work-item sums a contiguous segment,
 * work-item 0 scans the segment sums, then each work-item writes its segment's offsets.
 * tile_offsets has tiles + 1 entries; the last is the frame's number of bin entries (saturated
 * at 2^32 - 1, beyond any capacity, so it still reads as an overflow). */
__kernel void scan_tiles(__constant BinGrid* grid, __global const uint* tile_totals,
                         __global uint* tile_offsets, __local ulong* segment_sums) {
    uint tiles = grid->tiles_x * grid->tiles_y, lid = get_local_id(0), n = get_local_size(0);
    uint per_item = (tiles + n - 1) / n, begin = min(lid * per_item, tiles),
         end = min(begin + per_item, tiles);
    ulong sum = 0;
    for (uint i = begin; i < end; ++i) sum += tile_totals[i];
    segment_sums[lid] = sum;
    barrier(CLK_LOCAL_MEM_FENCE);
    if (lid == 0) {
        ulong running = 0;
        for (uint i = 0; i < n; ++i) {
            ulong segment = segment_sums[i];
            segment_sums[i] = running;
            running += segment;
        }
        tile_offsets[tiles] = (uint)min(running, (ulong)0xFFFFFFFFu);
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    ulong offset = segment_sums[lid];
    for (uint i = begin; i < end; ++i) {
        tile_offsets[i] = (uint)min(offset, (ulong)0xFFFFFFFFu);
        offset += tile_totals[i];
    }
}

/* Each (chunk, band) writes its triangle indices to the offsets it counted, visiting the same
 * (triangle, tile) pairs in the same order as count_bins. */
__kernel void scatter_bins(__global const TriSetup* tri_setup, __global const int4* tri_bounds,
                           __constant FrameParams* frame, __constant BinGrid* grid, __global uint* bin_counts,
                           __global const uint* tile_offsets, __global uint* bins) {
    uint chunk = get_global_id(0), band = get_global_id(1), first, end, tiles = grid->tiles_x * grid->tiles_y;
    if (chunk >= grid->chunks || band >= grid->bands) return;
    if (tile_offsets[tiles] > grid->capacity) return; /* the host grows the bins */
    int2 rows = band_rows(grid, band);
    int ox = (int)grid->origin_x, oy = (int)grid->origin_y, tiles_x = (int)grid->tiles_x;
    __global uint* cursors = bin_counts + (size_t)chunk * tiles;
    chunk_triangles(grid, frame, chunk, &first, &end);
    for (uint t = first; t < end; ++t) {
        int4 box = tri_bounds[t];
        if (box.x > box.z || small_triangle(box)) continue;
        for (int ty = max(box.y >> CLR_TILE_SHIFT, rows.x), ty_end = min(box.w >> CLR_TILE_SHIFT, rows.y);
             ty <= ty_end; ++ty) {
            int2 span = tile_span(tri_setup, t, box, ty, grid);
            int base = (ty - oy) * tiles_x - ox;
            /* This work-item owns its (tile, chunk) cursors: plain increments, no atomics. */
            for (int tx = span.x; tx <= span.y; ++tx) {
                uint tile = (uint)(base + tx);
                bins[tile_offsets[tile] + cursors[tile]++] = t;
            }
        }
    }
}

__kernel void rasterize_tiles(SURFACE_PARAMS, __constant BinGrid* grid, __global const uint* tile_offsets,
                              __global const uint* bins, __global ulong* visibility) {
    uint tile = get_global_id(0), tiles = grid->tiles_x * grid->tiles_y;
    if (tile >= tiles) return;
    /* Bins that overflowed were not written: the tile is left empty (so shading reads valid keys)
     * and the host runs the frame again with larger bins. */
    bool overflowed = tile_offsets[tiles] > grid->capacity;
    int tx = (int)(grid->origin_x + tile % grid->tiles_x), ty = (int)(grid->origin_y + tile / grid->tiles_x);
    int X0 = tx * CLR_TILE_SIZE, Y0 = ty * CLR_TILE_SIZE;
    const int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7);
    const int8 px = X0 + lane;
    ulong8 best[CLR_TILE_SIZE];
    for (int r = 0; r < CLR_TILE_SIZE; ++r) best[r] = (ulong8)(CLR_EMPTY_KEY);
    SurfaceInputs in = SURFACE_INPUTS;

    for (uint i = tile_offsets[tile], end = overflowed ? i : tile_offsets[tile + 1]; i < end; ++i) {
        uint t = bins[i];
        TriSetup s = tri_setup[t];
        int row0 = max(Y0, s.min_y) - Y0, row1 = min(Y0 + CLR_TILE_SIZE - 1, s.max_y) - Y0;
        long8 in_box = convert_long8(px >= s.min_x && px <= s.max_x);
        bool full = tile_fully_covered(&tri_setup[t], tx, ty);
        bool alpha_tested = (s.flags & CLR_TRI_ALPHA_TEST) != 0;
        /* Edge functions of the first row, stepped exactly (integers) from row to row. */
        long8 edge[4];
        for (int e = 0; e < 4; ++e)
            edge[e] =
                (long8)(EDGE_FUNCTION(s, e, X0, Y0 + row0)) + convert_long8(lane) * (256L * s.edge_a[e]);
        /* depth_at's operations, lane-wise, so every pixel gets the atomic path's float. */
        float8 zx = convert_float8(px - s.min_x) * s.z_dx;
        for (int r = row0; r <= row1; ++r) {
            float8 z = (float8)(s.z_ref) + (zx + (float8)((float)(Y0 + r - s.min_y) * s.z_dy));
            z = select((float8)(0.0f), z, z > 0.0f);
            long8 inside = in_box & convert_long8(z < 1.0f);
            if (!full) {
                for (int e = 0; e < 4; ++e) {
                    inside &= edge[e] >= 0;
                    edge[e] += 256L * s.edge_b[e];
                }
            }
            if (alpha_tested) {
                long lanes[CLR_TILE_SIZE];
                vstore8(inside, 0, lanes);
                for (int l = 0; l < CLR_TILE_SIZE; ++l)
                    if (lanes[l] && !alpha_test_passes(&in, t, X0 + l, Y0 + r)) lanes[l] = 0;
                inside = vload8(0, lanes);
            }
            ulong8 key = (convert_ulong8(as_uint8(z)) << 32) | (ulong8)(t);
            best[r] = select(best[r], min(best[r], key), as_ulong8(inside));
        }
    }

    int rows = min(CLR_TILE_SIZE, frame->height - Y0), cols = min(CLR_TILE_SIZE, frame->width - X0);
    for (int r = 0; r < rows; ++r) {
        __global ulong* row = visibility + (size_t)(Y0 + r) * frame->width + X0;
        if (cols == CLR_TILE_SIZE) {
            vstore8(best[r], 0, row);
        } else {
            ulong keys[CLR_TILE_SIZE];
            vstore8(best[r], 0, keys);
            for (int l = 0; l < cols; ++l) row[l] = keys[l];
        }
    }
}

#ifdef CLR_HAVE_INT64_ATOMICS
/* After rasterize_tiles: the small triangles the bins left out, one work-item each, every covered
 * pixel of its box (at most CLR_SMALL_TRIANGLE^2) an atomic min into the visibility buffer the
 * tiles wrote. The minimum over all keys is the same whichever kernel contributed a key. */
__kernel void rasterize_small_triangles(SURFACE_PARAMS, __global const int4* tri_bounds,
                                        __global ulong* visibility) {
    uint t = get_global_id(0);
    if (t >= frame->triangle_count) return;
    int4 box = tri_bounds[t];
    if (box.x > box.z || !small_triangle(box)) return;
    TriSetup s = tri_setup[t];
    bool alpha_tested = (s.flags & CLR_TRI_ALPHA_TEST) != 0;
    SurfaceInputs in = SURFACE_INPUTS;
    for (int py = box.y; py <= box.w; ++py)
        for (int px = box.x; px <= box.z; ++px) {
            bool inside = true;
            for (int e = 0; e < 4; ++e) inside &= EDGE_FUNCTION(s, e, px, py) >= 0;
            float z = depth_at(&s, px, py);
            if (inside && z < 1.0f && !(alpha_tested && !alpha_test_passes(&in, t, px, py)))
                atom_min(visibility + (size_t)py * frame->width + px, ((ulong)as_uint(z) << 32) | t);
        }
}
#endif

/* The empty key in the pixels outside the grid's tiles, which rasterize_tiles does not write: a 2D
 * launch over the pixels the last frame's grid covered (all of them for a new buffer), so that
 * every key outside the grid is empty again and readers of the whole buffer, and shading runs that
 * reach past the shaded rectangle, find no stale key. */
__kernel void clear_keys_outside_grid(__constant FrameParams* frame, __constant BinGrid* grid,
                                      __global ulong* visibility) {
    int px = get_global_id(0), py = get_global_id(1);
    if (px >= frame->width || py >= frame->height) return;
    int tx = px >> CLR_TILE_SHIFT, ty = py >> CLR_TILE_SHIFT;
    bool in_grid = tx >= (int)grid->origin_x && tx < (int)(grid->origin_x + grid->tiles_x) &&
                   ty >= (int)grid->origin_y && ty < (int)(grid->origin_y + grid->tiles_y);
    if (!in_grid) visibility[(size_t)py * frame->width + px] = CLR_EMPTY_KEY;
}
