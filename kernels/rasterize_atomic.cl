/* rasterize_atomic.cl: stage 3, the portable coverage path. One work-item per triangle walks the
 * rows of its bounding box, finds each row's covered span exactly (covered_span) and resolves
 * depth with an atomic min of (depth bits << 32 | triangle index) into the visibility buffer, so
 * the result does not depend on execution order. Alpha-tested fragments (MASK) are discarded
 * here, before the depth test, so they never win it. */

/* Loads triangle t's setup into s, or returns from the kernel when the opaque pass draws nothing
 * of it: its bounds are empty (culled or blended), and a culled triangle's record may not have
 * been written this frame (setup_triangle_groups). */
#define LOAD_OPAQUE_TRIANGLE(s, t)                           \
    uint t = get_global_id(0);                               \
    if (t >= frame->triangle_count) return;                  \
    int4 box = tri_bounds[t];                                \
    if (box.x > box.z) return;                               \
    TriSetup s = tri_setup[t];                               \
    bool alpha_tested = (s.flags & CLR_TRI_ALPHA_TEST) != 0; \
    SurfaceInputs in = SURFACE_INPUTS;

#define DISCARDED_BY_ALPHA(t, px, py) (alpha_tested && !alpha_test_passes(&in, t, px, py))

#ifdef CLR_HAVE_INT64_ATOMICS
__kernel void rasterize_atomic(SURFACE_PARAMS, __global const int4* tri_bounds, __global ulong* visibility) {
    LOAD_OPAQUE_TRIANGLE(s, t)
    FOR_EACH_COVERED_PIXEL(s, px, py) {
        float z = depth_at(&s, px, py);
        if (z < 1.0f && !DISCARDED_BY_ALPHA(t, px, py))
            atom_min(visibility + (size_t)py * frame->width + px, ((ulong)as_uint(z) << 32) | t);
    }
}
#endif

/* The two-pass fallback for devices without 64-bit atomics: pass 1 keeps the minimum depth bits,
 * pass 2 the minimum triangle index among the fragments at exactly that depth; pack_visibility
 * then forms the keys the 64-bit path produces. */
__kernel void rasterize_depth32(SURFACE_PARAMS, __global const int4* tri_bounds, __global uint* depth) {
    LOAD_OPAQUE_TRIANGLE(s, t)
    FOR_EACH_COVERED_PIXEL(s, px, py) {
        float z = depth_at(&s, px, py);
        if (z < 1.0f && !DISCARDED_BY_ALPHA(t, px, py))
            atomic_min(depth + (size_t)py * frame->width + px, as_uint(z));
    }
}

__kernel void rasterize_id32(SURFACE_PARAMS, __global const int4* tri_bounds, __global const uint* depth,
                             __global uint* ids) {
    LOAD_OPAQUE_TRIANGLE(s, t)
    FOR_EACH_COVERED_PIXEL(s, px, py) {
        size_t p = (size_t)py * frame->width + px;
        float z = depth_at(&s, px, py);
        if (z < 1.0f && as_uint(z) == depth[p] && !DISCARDED_BY_ALPHA(t, px, py)) atomic_min(ids + p, t);
    }
}

__kernel void pack_visibility(__global const uint* depth, __global const uint* ids,
                              __constant FrameParams* frame, __global ulong* visibility) {
    size_t p = get_global_id(0);
    if (p >= (size_t)frame->width * frame->height) return;
    visibility[p] = ((ulong)depth[p] << 32) | ids[p];
}

/* Coverage count (--aov coverage): how many triangles pass the edge test at each pixel, whatever
 * their depth or alpha, so a double hit on a shared edge shows as 2 and a crack as 0. It reads
 * every record's flags: the host completes culled records first (complete_culled_records). */
__kernel void count_coverage(__global const TriSetup* tri_setup, __constant FrameParams* frame,
                             __global uint* counts) {
    uint t = get_global_id(0);
    if (t >= frame->triangle_count) return;
    TriSetup s = tri_setup[t];
    if (s.flags & CLR_TRI_CULLED) return;
    FOR_EACH_COVERED_PIXEL(s, px, py) atomic_inc(counts + (size_t)py * frame->width + px);
}
