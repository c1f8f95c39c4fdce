/* setup_triangles.cl: stage 2. project_vertices (one work-item per vertex) classifies each vertex
 * against the frustum, the near plane and the guard band and snaps it to 1/256 pixel; then
 * setup_triangles (one work-item per triangle): near-plane and guard-band clipping in homogeneous
 * coordinates where a vertex needs it, culling, and the exact integer edge functions, bounding
 * box and depth plane that coverage needs (TriSetup). */

#define CLR_MAX_POLYGON 9 /* a triangle clipped by the near plane and four guard planes */
#define CLR_LABEL_NEAR 3  /* polygon edge labels: 0..2 = the triangle's edges */
#define CLR_LABEL_GUARD 4

/* Signed distance of clip-space vertex c to clip plane `plane`, >= 0 inside: 0 near (z >= -w),
 * 1..4 the guard band x_window >= -G, x_window <= G, y_window >= -G, y_window <= G. */
float clip_plane_distance(float4 c, int plane, float hw, float hh) {
    const float g = CLR_GUARD_BAND_CLIP;
    switch (plane) {
        case 0:
            return c.z + c.w;
        case 1:
            return c.x * hw + c.w * (hw + g);
        case 2:
            return c.w * (g - hw) - c.x * hw;
        case 3:
            return c.y * hh + c.w * (hh + g);
        default:
            return c.w * (g - hh) - c.y * hh;
    }
}

bool clip_vertex_less(float4 a, float4 b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    if (a.z != b.z) return a.z < b.z;
    return a.w < b.w;
}

/* The point where segment a-b crosses a plane, computed from the lexicographically smaller end:
 * two triangles sharing the edge get bit-identical points, so clipping opens no crack. */
float4 clip_intersection(float4 a, float da, float4 b, float db) {
    if (clip_vertex_less(b, a)) {
        float4 tv = a;
        a = b;
        b = tv;
        float td = da;
        da = db;
        db = td;
    }
    float t = da / (da - db);
    return a + t * (b - a);
}

/* Sutherland-Hodgman against one plane. label[i] names the triangle edge (or plane) that the
 * polygon edge from vertex i to vertex i+1 lies on. */
void clip_polygon(float4* v, int* label, int* count, int plane, float hw, float hh) {
    float4 out_v[CLR_MAX_POLYGON];
    int out_label[CLR_MAX_POLYGON];
    int n = *count, m = 0;
    int plane_label = plane == 0 ? CLR_LABEL_NEAR : CLR_LABEL_GUARD;
    for (int i = 0; i < n; ++i) {
        int j = i + 1 == n ? 0 : i + 1;
        float di = clip_plane_distance(v[i], plane, hw, hh);
        float dj = clip_plane_distance(v[j], plane, hw, hh);
        if (di >= 0.0f && m < CLR_MAX_POLYGON) {
            out_v[m] = v[i];
            out_label[m++] = label[i];
        }
        if ((di >= 0.0f) != (dj >= 0.0f) && m < CLR_MAX_POLYGON) {
            out_v[m] = clip_intersection(v[i], di, v[j], dj);
            out_label[m++] = di >= 0.0f ? plane_label : label[i];
        }
    }
    for (int i = 0; i < m; ++i) {
        v[i] = out_v[i];
        label[i] = out_label[i];
    }
    *count = m;
}

/* Viewport transform and snapping of clip-space c to 1/256 pixel; false when w <= 0 or the window
 * position is not finite. project_vertices and the clipping path both use it, so a vertex gets the
 * same bits either way. */
bool snap_to_window(float4 c, float hw, float hh, long* x, long* y, float* z) {
    if (!(c.w > 0.0f)) return false;
    float xw = (c.x / c.w + 1.0f) * hw;
    float yw = (c.y / c.w + 1.0f) * hh;
    float zw = (c.z / c.w) * 0.5f + 0.5f;
    if (!isfinite(xw) || !isfinite(yw) || !isfinite(zw)) return false;
    /* A vertex clipped onto the guard band may land just beyond it by float rounding on a very
     * long edge: it belongs on the band, and guard-band edges are dropped anyway. */
    xw = clamp(xw, -CLR_GUARD_BAND_PIXELS, CLR_GUARD_BAND_PIXELS);
    yw = clamp(yw, -CLR_GUARD_BAND_PIXELS, CLR_GUARD_BAND_PIXELS);
    *x = (long)rint(xw * 256.0f);
    *y = (long)rint(yw * 256.0f);
    *z = zw;
    return true;
}

/* Stage 2a, one work-item per transformed vertex: the per-vertex half of setup. A vertex of a
 * closed mesh belongs to about six triangles; its outcodes and, when it needs no clipping, its
 * snapped window position are computed once here instead of once per triangle. */
WindowVertex project_vertex(uint v, __global const float* clip_pos, __constant FrameParams* frame) {
    float4 c = vload4(v, clip_pos);
    WindowVertex out = {0, 0, 0.0f, 0u};
    if (!all(isfinite(c))) {
        out.outside = CLR_VERTEX_NONFINITE;
    } else {
        float hw = 0.5f * (float)frame->width, hh = 0.5f * (float)frame->height;
        uint codes = (c.x < -c.w ? 1u : 0u) | (c.x > c.w ? 2u : 0u) | (c.y < -c.w ? 4u : 0u) |
                     (c.y > c.w ? 8u : 0u) | (c.z < -c.w ? 16u : 0u) | (c.z > c.w ? 32u : 0u);
        for (int plane = 0; plane < 5; ++plane)
            if (clip_plane_distance(c, plane, hw, hh) < 0.0f) codes |= CLR_VERTEX_CLIP_NEAR << plane;
        long x = 0, y = 0;
        float z = 0.0f;
        if (!snap_to_window(c, hw, hh, &x, &y, &z)) codes |= CLR_VERTEX_NO_WINDOW;
        out.x = (int)x; /* |x| <= 2^29 */
        out.y = (int)y;
        out.z = z;
        out.outside = codes;
    }
    return out;
}

__kernel void project_vertices(__global const float* clip_pos, __constant FrameParams* frame,
                               __global WindowVertex* window_pos) {
    uint v = get_global_id(0);
    if (v >= frame->vertex_count) return;
    window_pos[v] = project_vertex(v, clip_pos, frame);
}

/* Alpha MASK varies per fragment only with a base colour texture or vertex colours (tested in
 * coverage); otherwise it keeps or discards (*discarded) every triangle of the material here.
 * BLEND triangles are left to blend_pixels when the scene's blending is on. */
uint material_alpha_flags(__global const MaterialRecord* material, __constant FrameParams* frame,
                          bool* discarded) {
    uint alpha_flags = 0;
    *discarded = false;
    if (material->alpha_mode == CLR_ALPHA_MASK) {
        bool varies = false;
#ifdef CLR_TEXTURES
        varies |= material->base_color_texture.texture >= 0;
#endif
#ifdef CLR_USE_VERTEX_COLORS
        varies |= VERTEX_COLORS(frame);
#endif
        if (varies)
            alpha_flags = CLR_TRI_ALPHA_TEST;
        else
            *discarded = material->base_color[3] < material->alpha_cutoff;
    }
#if defined(CLR_BLEND) || defined(CLR_GENERAL)
    if (material->alpha_mode == CLR_ALPHA_BLEND && SCENE_LIGHTING(frame)) alpha_flags = CLR_TRI_BLEND;
#endif
    return alpha_flags;
}

/* The tri_bounds entry of a triangle no pixel pass draws (culled, or alpha-blended). */
#define CULLED_BOUNDS ((int4)(CLR_CULLED_BOX_MIN, CLR_CULLED_BOX_MIN, CLR_CULLED_BOX_MAX, CLR_CULLED_BOX_MAX))

/* A slot that no triangle path draws: CLR_TRI_CULLED, the rest as complete_culled_tri_setup
 * (clraster_types.h) makes it. */
TriSetup culled_tri_setup(void) {
    TriSetup s;
    complete_culled_tri_setup(&s);
    s.flags = CLR_TRI_CULLED;
    return s;
}

/* The setup of triangle t (flags CLR_TRI_CULLED and an empty box when nothing of it is drawn). */
TriSetup setup_triangle(uint t, __global const uint* indices, __global const DrawRecord* draws,
                        __global const MaterialRecord* materials, __global const float* clip_pos,
                        __global const WindowVertex* window_pos, __constant FrameParams* frame) {
    TriSetup s = culled_tri_setup();

    uint d = find_draw_by_triangle(draws, frame->draw_count, t);
    __global const DrawRecord* draw = &draws[d];
    s.draw = d;
    for (int i = 0; i < 3; ++i) s.vertex[i] = draw->dst_vertex_offset;
    if (draw->flags & (CLR_DRAW_LINES | CLR_DRAW_POINTS)) return s; /* setup_lines fills the slot */
    uint first = draw->src_index_offset + 3 * (t - draw->dst_triangle_offset);
    uint local_index[3] = {indices[first], indices[first + 1], indices[first + 2]};
    s.draw = d;
    for (int i = 0; i < 3; ++i)
        s.vertex[i] = draw->dst_vertex_offset + min(local_index[i], draw->vertex_count - 1);
    if (local_index[0] >= draw->vertex_count || local_index[1] >= draw->vertex_count ||
        local_index[2] >= draw->vertex_count) {
        return s; /* the host validates indices; never read out of bounds regardless */
    }

    WindowVertex wv[3] = {window_pos[s.vertex[0]], window_pos[s.vertex[1]], window_pos[s.vertex[2]]};
    uint any_outside = wv[0].outside | wv[1].outside | wv[2].outside;
    uint all_outside = wv[0].outside & wv[1].outside & wv[2].outside;
    if (any_outside & CLR_VERTEX_NONFINITE) {
        s.flags |= CLR_TRI_NONFINITE;
        return s;
    }
    /* Trivial reject: all three vertices outside one frustum plane. */
    if (all_outside & CLR_VERTEX_FRUSTUM) return s;

    /* The polygon to draw in snapped window coordinates: the triangle itself when no vertex lies
     * beyond the near plane or the guard band (its vertices projected once by project_vertices),
     * else the triangle clipped against those planes. label[i] names the edge from i to i + 1. */
    long Xp[CLR_MAX_POLYGON], Yp[CLR_MAX_POLYGON];
    float Zp[CLR_MAX_POLYGON];
    int label[CLR_MAX_POLYGON];
    int n = 3;
    if (!(any_outside & CLR_VERTEX_CLIP)) {
        if (any_outside & CLR_VERTEX_NO_WINDOW) return s;
        for (int i = 0; i < 3; ++i) {
            Xp[i] = wv[i].x;
            Yp[i] = wv[i].y;
            Zp[i] = wv[i].z;
            label[i] = i;
        }
    } else {
        float4 v[CLR_MAX_POLYGON];
        for (int i = 0; i < 3; ++i) {
            v[i] = vload4(s.vertex[i], clip_pos);
            label[i] = i;
        }
        float hw = 0.5f * (float)frame->width, hh = 0.5f * (float)frame->height;
        for (int plane = 0; plane < 5; ++plane) {
            bool crosses = false;
            for (int i = 0; i < n; ++i) crosses |= clip_plane_distance(v[i], plane, hw, hh) < 0.0f;
            if (crosses) clip_polygon(v, label, &n, plane, hw, hh);
        }
        s.flags |= CLR_TRI_CLIPPED;
        for (int i = 0; i < n; ++i)
            if (!snap_to_window(v[i], hw, hh, &Xp[i], &Yp[i], &Zp[i])) return s;
    }

    /* A vertex that snaps onto its predecessor ends a zero-length edge: drop that edge. */
    long X[CLR_MAX_POLYGON], Y[CLR_MAX_POLYGON];
    float Z[CLR_MAX_POLYGON];
    int m = 0;
    for (int i = 0; i < n; ++i) {
        if (m > 0 && Xp[i] == X[m - 1] && Yp[i] == Y[m - 1]) {
            label[m - 1] = label[i];
            continue;
        }
        X[m] = Xp[i];
        Y[m] = Yp[i];
        Z[m] = Zp[i];
        label[m++] = label[i];
    }
    if (m > 1 && X[m - 1] == X[0] && Y[m - 1] == Y[0]) --m;
    if (m < 3) return s;

    /* Twice the signed area in 1/65536 pixel^2; |X|, |Y| < 2^29 keep the sum below 2^63. */
    long area = 0;
    for (int i = 0; i < m; ++i) {
        int j = i + 1 == m ? 0 : i + 1;
        area += X[i] * Y[j] - X[j] * Y[i];
    }
    if (area == 0) return s;
    __global const MaterialRecord* material = &materials[draw->material];
    bool front = (area > 0) != ((draw->flags & CLR_DRAW_MIRRORED) != 0);
    if (!front && !(material->flags & CLR_MATERIAL_DOUBLE_SIDED)) return s;
    bool discarded;
    uint alpha_flags = material_alpha_flags(material, frame, &discarded);
    if (discarded) return s;

    /* Edge functions (evaluated by EDGE_FUNCTION, raster_common.cl), counter-clockwise; guard-band
     * edges lie outside every viewport. */
    int edges = 0;
    for (int i = 0; i < m; ++i) {
        if (label[i] == CLR_LABEL_GUARD) continue;
        int j = i + 1 == m ? 0 : i + 1;
        int p = area > 0 ? i : j, q = area > 0 ? j : i;
        long dx = X[q] - X[p], dy = Y[q] - Y[p];
        /* Top-left rule in image orientation (rows top first): with y up and the interior on the
         * left, a left edge goes down (dy < 0) and a top edge goes in -x. */
        bool top_left = dy < 0 || (dy == 0 && dx < 0);
        if (edges == 4) return s; /* impossible for a convex clip */
        s.edge_a[edges] = (int)(-dy);
        s.edge_b[edges] = (int)dx;
        s.edge_c[edges] = dx * (128 - Y[p]) - dy * (128 - X[p]) - (top_left ? 0 : 1);
        ++edges;
    }

    /* Pixels whose centres (256 px + 128) lie inside the snapped bounding box. */
    long lo_x = X[0], hi_x = X[0], lo_y = Y[0], hi_y = Y[0];
    for (int i = 1; i < m; ++i) {
        lo_x = min(lo_x, X[i]);
        hi_x = max(hi_x, X[i]);
        lo_y = min(lo_y, Y[i]);
        hi_y = max(hi_y, Y[i]);
    }
    long px0 = -((128 - lo_x) >> 8), px1 = (hi_x - 128) >> 8;
    long py0 = -((128 - lo_y) >> 8), py1 = (hi_y - 128) >> 8;
    px0 = max(px0, 0L);
    py0 = max(py0, 0L);
    px1 = min(px1, (long)frame->width - 1);
    py1 = min(py1, (long)frame->height - 1);
    if (px0 > px1 || py0 > py1) return s;
    s.min_x = (int)px0;
    s.max_x = (int)px1;
    s.min_y = (int)py0;
    s.max_y = (int)py1;

    /* Depth plane through the best-conditioned fan triangle of the polygon. */
    int j = 1;
    long best = 0;
    for (int i = 1; i + 1 < m; ++i) {
        long a = (X[i] - X[0]) * (Y[i + 1] - Y[0]) - (X[i + 1] - X[0]) * (Y[i] - Y[0]);
        if (abs(a) > best) {
            best = abs(a);
            j = i;
        }
    }
    long ax = X[j] - X[0], ay = Y[j] - Y[0], bx = X[j + 1] - X[0], by = Y[j + 1] - Y[0];
    float det = (float)(ax * by - bx * ay);
    float dz1 = Z[j] - Z[0], dz2 = Z[j + 1] - Z[0];
    float gx = (dz1 * (float)by - dz2 * (float)ay) / det; /* per 1/256 pixel */
    float gy = (dz2 * (float)ax - dz1 * (float)bx) / det;
    float ox = (float)(px0 * 256 + 128 - X[0]), oy = (float)(py0 * 256 + 128 - Y[0]);
    s.z_dx = gx * 256.0f;
    s.z_dy = gy * 256.0f;
    s.z_ref = Z[0] + (gx * ox + gy * oy);
    s.flags = (s.flags & CLR_TRI_CLIPPED) | (front ? 0u : CLR_TRI_BACKFACE) | alpha_flags;
    return s;
}

void store_triangle_setup(uint t, TriSetup s, __global TriSetup* tri_setup, __global int4* tri_bounds) {
    tri_setup[t] = s;
    /* The binned path's compact view (16 bytes, not 112): the box of what the opaque pass draws. */
    tri_bounds[t] = (s.flags & (CLR_TRI_CULLED | CLR_TRI_BLEND)) ? CULLED_BOUNDS
                                                                 : (int4)(s.min_x, s.min_y, s.max_x, s.max_y);
}

/* The barycentric planes of a drawn triangle (setup_attributes.cl, later in the setup program). */
void store_triangle_attributes(uint t, uint v0, uint v1, uint v2, int ox, int oy,
                               __global const float* clip_pos, __constant FrameParams* frame,
                               __global TriAttributes* tri_attrib);

/* setup_triangle's record and bounds for triangle t, and its barycentric planes when it is drawn:
 * what setup_triangle_groups writes for a triangle it leaves to the scalar function. */
void set_up_triangle_with_attributes(uint t, __global const uint* indices, __global const DrawRecord* draws,
                                     __global const MaterialRecord* materials, __global const float* clip_pos,
                                     __global const WindowVertex* window_pos, __constant FrameParams* frame,
                                     __global TriSetup* tri_setup, __global int4* tri_bounds,
                                     __global TriAttributes* tri_attrib) {
    TriSetup s = setup_triangle(t, indices, draws, materials, clip_pos, window_pos, frame);
    store_triangle_setup(t, s, tri_setup, tri_bounds);
    if (!(s.flags & CLR_TRI_CULLED))
        store_triangle_attributes(t, s.vertex[0], s.vertex[1], s.vertex[2], s.min_x, s.min_y, clip_pos, frame,
                                  tri_attrib);
}

__kernel void setup_triangles(__global const uint* indices, __global const DrawRecord* draws,
                              __global const MaterialRecord* materials, __global const float* clip_pos,
                              __global const WindowVertex* window_pos, __constant FrameParams* frame,
                              __global TriSetup* tri_setup, __global int4* tri_bounds) {
    uint t = get_global_id(0);
    if (t >= frame->triangle_count) return;
    store_triangle_setup(t, setup_triangle(t, indices, draws, materials, clip_pos, window_pos, frame),
                         tri_setup, tri_bounds);
}

/* setup_triangle_groups writes no record for a triangle it culls (except in blended draws, whose
 * records blend_pixels reads): this fills in those records, setup_triangle's culled result, for
 * host readback and count_coverage (the frame's other kernels never read them). Records of drawn triangles,
 * and the slots of segments and points (setup_lines'), stay as they are. */
__kernel void complete_culled_records(__global const uint* indices, __global const DrawRecord* draws,
                                      __global const MaterialRecord* materials,
                                      __global const float* clip_pos, __global const WindowVertex* window_pos,
                                      __constant FrameParams* frame, __global TriSetup* tri_setup) {
    uint t = get_global_id(0);
    if (t >= frame->triangle_count) return;
    TriSetup s = setup_triangle(t, indices, draws, materials, clip_pos, window_pos, frame);
    if ((s.flags & CLR_TRI_CULLED) && !(draws[s.draw].flags & (CLR_DRAW_LINES | CLR_DRAW_POINTS)))
        tri_setup[t] = s;
}

/* ---- Setup at SIMD width (CPU devices) ----
 * project_vertex_groups and setup_triangle_groups give each work-item CLR_SETUP_LANES consecutive
 * vertices or triangles in explicit vector types, a lane each: PoCL's work-item loop vectoriser
 * runs the kernels above one item at a time in scalar code, while explicit vectors reach LLVM as
 * vectors. Every lane evaluates project_vertex's and setup_triangle's operations on the same
 * values (exact integers after snapping; the same uncontracted, correctly rounded float
 * operations), so window_pos, tri_setup and tri_bounds are bit-identical to the scalar kernels'
 * (except that the records of culled triangles are not written: complete_culled_records).
 * Lanes that need clipping, groups that span two draws or lie in a line or point draw, and the
 * last, partial group take the scalar functions. */
#ifndef CLR_SETUP_LANES
#define CLR_SETUP_LANES 8
#endif
#if CLR_SETUP_LANES == 16
typedef float16 floatS;
typedef int16 intS;
typedef uint16 uintS;
typedef long16 longS;
#define convert_floatS convert_float16
#define convert_intS convert_int16
#define convert_longS convert_long16
#define as_intS as_int16
#define as_uintS as_uint16
#define vloadS vload16
#define vstoreS vstore16
#elif CLR_SETUP_LANES == 8
typedef float8 floatS;
typedef int8 intS;
typedef uint8 uintS;
typedef long8 longS;
#define convert_floatS convert_float8
#define convert_intS convert_int8
#define convert_longS convert_long8
#define as_intS as_int8
#define as_uintS as_uint8
#define vloadS vload8
#define vstoreS vstore8
#else
#error "CLR_SETUP_LANES must be 8 or 16"
#endif
#define SETUP_LANES CLR_SETUP_LANES

/* A lane mask (-1 true, 0 false) as a bit of a code word. Never bit 0: LLVM folds the mask
 * (a sign-extended vector of i1) anded with 1 into a zero-extension of that i1 vector, and
 * Oclgrind 21.10 zero-extends a vector of i1 to 0xFF per true lane, not 1 (all eight low bits of
 * the outcode set). Bit 0 comes from outcode_pair_bits. */
uintS mask_bit(intS mask, uint bit) {
    return select((uintS)(0u), (uintS)(bit), mask);
}

/* The outcode bits of two opposite frustum planes, both possible when w < 0: four cases chosen by
 * selects, so no lane's value is a bare zero-extended mask (see mask_bit). */
uintS outcode_pair_bits(intS below, intS above, uint below_bit) {
    uint above_bit = below_bit << 1;
    return select(select((uintS)(0u), (uintS)(above_bit), above),
                  select((uintS)(below_bit), (uintS)(below_bit | above_bit), above), below);
}

/* The x, y, z, w components of SETUP_LANES consecutive clip-space vertices from `base`. */
void load_clip_group(__global const float* base, floatS* x, floatS* y, floatS* z, floatS* w) {
    float16 a = vload16(0, base), b = vload16(1, base);
#if SETUP_LANES == 16
    float16 c = vload16(2, base), d = vload16(3, base);
    *x = (float16)(a.s048c, b.s048c, c.s048c, d.s048c);
    *y = (float16)(a.s159d, b.s159d, c.s159d, d.s159d);
    *z = (float16)(a.s26ae, b.s26ae, c.s26ae, d.s26ae);
    *w = (float16)(a.s37bf, b.s37bf, c.s37bf, d.s37bf);
#else
    *x = (float8)(a.s048c, b.s048c);
    *y = (float8)(a.s159d, b.s159d);
    *z = (float8)(a.s26ae, b.s26ae);
    *w = (float8)(a.s37bf, b.s37bf);
#endif
}

/* project_vertex for SETUP_LANES vertices per work-item. */
__kernel void project_vertex_groups(__global const float* clip_pos, __constant FrameParams* frame,
                                    __global WindowVertex* window_pos) {
    uint first = get_global_id(0) * SETUP_LANES, count = frame->vertex_count;
    if (first >= count) return;
    if (count - first < SETUP_LANES) {
        for (uint v = first; v < count; ++v) window_pos[v] = project_vertex(v, clip_pos, frame);
        return;
    }
    floatS x, y, z, w;
    load_clip_group(clip_pos + (size_t)first * 4, &x, &y, &z, &w);
    const float hw = 0.5f * (float)frame->width, hh = 0.5f * (float)frame->height;
    const float g = CLR_GUARD_BAND_CLIP;
    intS finite = isfinite(x) & isfinite(y) & isfinite(z) & isfinite(w);
    uintS codes = outcode_pair_bits(x<-w, x> w, 1u) | outcode_pair_bits(y<-w, y> w, 4u) |
                  outcode_pair_bits(z<-w, z> w, 16u);
    /* clip_plane_distance's five planes, lane-wise. */
    codes |= mask_bit(z + w < 0.0f, CLR_VERTEX_CLIP_NEAR);
    codes |= mask_bit(x * hw + w * (hw + g) < 0.0f, CLR_VERTEX_CLIP_NEAR << 1);
    codes |= mask_bit(w * (g - hw) - x * hw < 0.0f, CLR_VERTEX_CLIP_NEAR << 2);
    codes |= mask_bit(y * hh + w * (hh + g) < 0.0f, CLR_VERTEX_CLIP_NEAR << 3);
    codes |= mask_bit(w * (g - hh) - y * hh < 0.0f, CLR_VERTEX_CLIP_NEAR << 4);
    /* snap_to_window, lane-wise. */
    floatS xw = (x / w + 1.0f) * hw, yw = (y / w + 1.0f) * hh, zw = (z / w) * 0.5f + 0.5f;
    intS window = finite & (w > 0.0f) & isfinite(xw) & isfinite(yw) & isfinite(zw);
    codes |= mask_bit(~window, CLR_VERTEX_NO_WINDOW);
    xw = select((floatS)(0.0f), clamp(xw, -CLR_GUARD_BAND_PIXELS, CLR_GUARD_BAND_PIXELS), window);
    yw = select((floatS)(0.0f), clamp(yw, -CLR_GUARD_BAND_PIXELS, CLR_GUARD_BAND_PIXELS), window);
    int sx[SETUP_LANES], sy[SETUP_LANES], sz[SETUP_LANES];
    uint outside[SETUP_LANES];
    vstoreS(convert_intS(rint(xw * 256.0f)), 0, sx); /* |x| <= 2^29 */
    vstoreS(convert_intS(rint(yw * 256.0f)), 0, sy);
    vstoreS(as_intS(select((floatS)(0.0f), zw, window)), 0, sz);
    vstoreS(select((uintS)(CLR_VERTEX_NONFINITE), codes, finite), 0, outside);
    __global int* out = (__global int*)(window_pos + first);
    for (int i = 0; i < SETUP_LANES; ++i) vstore4((int4)(sx[i], sy[i], sz[i], (int)outside[i]), i, out);
}

/* The window vertices vertex[0..SETUP_LANES) as x, y, z and outcode vectors: loaded 16 bytes a
 * vertex and transposed in registers (a private array of narrow stores read back as one vector
 * stalls on store forwarding). */
void gather_window_group(__global const WindowVertex* window_pos, const uint* vertex, intS* x, intS* y,
                         floatS* z, uintS* outside) {
    __global const int* words = (__global const int*)window_pos;
    int16 a = (int16)(vload4(vertex[0], words), vload4(vertex[1], words), vload4(vertex[2], words),
                      vload4(vertex[3], words));
    int16 b = (int16)(vload4(vertex[4], words), vload4(vertex[5], words), vload4(vertex[6], words),
                      vload4(vertex[7], words));
#if SETUP_LANES == 16
    int16 c = (int16)(vload4(vertex[8], words), vload4(vertex[9], words), vload4(vertex[10], words),
                      vload4(vertex[11], words));
    int16 d = (int16)(vload4(vertex[12], words), vload4(vertex[13], words), vload4(vertex[14], words),
                      vload4(vertex[15], words));
    *x = (int16)(a.s048c, b.s048c, c.s048c, d.s048c);
    *y = (int16)(a.s159d, b.s159d, c.s159d, d.s159d);
    *z = as_float16((int16)(a.s26ae, b.s26ae, c.s26ae, d.s26ae));
    *outside = as_uint16((int16)(a.s37bf, b.s37bf, c.s37bf, d.s37bf));
#else
    *x = (int8)(a.s048c, b.s048c);
    *y = (int8)(a.s159d, b.s159d);
    *z = as_float8((int8)(a.s26ae, b.s26ae));
    *outside = as_uint8((int8)(a.s37bf, b.s37bf));
#endif
}

/* setup_triangle for SETUP_LANES triangles of one draw per work-item. Without clipping a triangle
 * is its three snapped vertices: setup_triangle's zero-length-edge step then culls exactly the
 * triangles of zero area, edges are slots 0..2 in vertex order, and the fan of the depth plane
 * is the triangle itself, which is what the lanes compute. */
__kernel void setup_triangle_groups(__global const uint* indices, __global const DrawRecord* draws,
                                    __global const MaterialRecord* materials, __global const float* clip_pos,
                                    __global const WindowVertex* window_pos, __constant FrameParams* frame,
                                    __global TriSetup* tri_setup, __global int4* tri_bounds,
                                    __global TriAttributes* tri_attrib) {
    uint first = get_global_id(0) * SETUP_LANES, count = frame->triangle_count;
    if (first >= count) return;
    uint d = find_draw_by_triangle(draws, frame->draw_count, first);
    __global const DrawRecord* draw = &draws[d];
    if (count - first < SETUP_LANES || (draw->flags & (CLR_DRAW_LINES | CLR_DRAW_POINTS)) ||
        first + SETUP_LANES > draw->dst_triangle_offset + draw->triangle_count) {
        for (uint t = first; t < min(first + SETUP_LANES, count); ++t)
            set_up_triangle_with_attributes(t, indices, draws, materials, clip_pos, window_pos, frame,
                                            tri_setup, tri_bounds, tri_attrib);
        return;
    }

    /* Indices lane by lane; window vertices 16 bytes at a time, put into vectors in registers. */
    __global const uint* tri_indices =
        indices + draw->src_index_offset + 3 * (first - draw->dst_triangle_offset);
    const uint vertex_count = draw->vertex_count, vertex_offset = draw->dst_vertex_offset;
    uint vertex[3][SETUP_LANES], bad_index[SETUP_LANES];
    for (int i = 0; i < SETUP_LANES; ++i) {
        uint bad = 0;
        for (int k = 0; k < 3; ++k) {
            uint local_index = tri_indices[3 * i + k];
            bad |= local_index >= vertex_count;
            vertex[k][i] = vertex_offset + min(local_index, vertex_count - 1);
        }
        bad_index[i] = bad;
    }
    intS X0, X1, X2, Y0, Y1, Y2;
    floatS Z0, Z1, Z2;
    uintS o0, o1, o2;
    gather_window_group(window_pos, vertex[0], &X0, &Y0, &Z0, &o0);
    gather_window_group(window_pos, vertex[1], &X1, &Y1, &Z1, &o1);
    gather_window_group(window_pos, vertex[2], &X2, &Y2, &Z2, &o2);
    uintS any_outside = o0 | o1 | o2, all_outside = o0 & o1 & o2;

    /* setup_triangle's early returns, in its order. */
    intS invalid = vloadS(0, bad_index) != 0;
    intS nonfinite = ~invalid & ((any_outside & CLR_VERTEX_NONFINITE) != 0);
    intS rejected = invalid | nonfinite | ((all_outside & CLR_VERTEX_FRUSTUM) != 0);
    intS clipped = ~rejected & ((any_outside & CLR_VERTEX_CLIP) != 0);
    intS culled = rejected | clipped | ((any_outside & CLR_VERTEX_NO_WINDOW) != 0);

    longS lx0 = convert_longS(X0), lx1 = convert_longS(X1), lx2 = convert_longS(X2);
    longS ly0 = convert_longS(Y0), ly1 = convert_longS(Y1), ly2 = convert_longS(Y2);
    longS area = (lx0 * ly1 - lx1 * ly0) + (lx1 * ly2 - lx2 * ly1) + (lx2 * ly0 - lx0 * ly2);
    intS ccw = convert_intS(area > 0);
    culled |= convert_intS(area == 0);
    __global const MaterialRecord* material = &materials[draw->material];
    intS front = (draw->flags & CLR_DRAW_MIRRORED) ? ~ccw : ccw;
    if (!(material->flags & CLR_MATERIAL_DOUBLE_SIDED)) culled |= ~front;
    bool discarded;
    uint alpha_flags = material_alpha_flags(material, frame, &discarded);
    if (discarded) culled = (intS)(-1);

    /* Pixels whose centres lie inside the snapped bounding box (|X|, |Y| <= 2^29: ints suffice). */
    const intS zero = (intS)(0), last_x = (intS)(frame->width - 1), last_y = (intS)(frame->height - 1);
    intS px0 = max(-((128 - min(min(X0, X1), X2)) >> 8), zero),
         px1 = min((max(max(X0, X1), X2) - 128) >> 8, last_x);
    intS py0 = max(-((128 - min(min(Y0, Y1), Y2)) >> 8), zero),
         py1 = min((max(max(Y0, Y1), Y2) - 128) >> 8, last_y);
    culled |= (px0 > px1) | (py0 > py1);

    /* Edges (i, i + 1) of the counter-clockwise order, the top-left rule folded into c. */
    long edge_c[3][SETUP_LANES];
    int edge_a[3][SETUP_LANES], edge_b[3][SETUP_LANES];
    for (int e = 0; e < 3; ++e) {
        intS Xi = e == 0 ? X0 : e == 1 ? X1 : X2, Yi = e == 0 ? Y0 : e == 1 ? Y1 : Y2;
        intS Xj = e == 0 ? X1 : e == 1 ? X2 : X0, Yj = e == 0 ? Y1 : e == 1 ? Y2 : Y0;
        intS Xp = select(Xj, Xi, ccw), Yp = select(Yj, Yi, ccw);
        intS dx = select(Xi, Xj, ccw) - Xp, dy = select(Yi, Yj, ccw) - Yp;
        intS top_left = (dy < 0) | ((dy == 0) & (dx < 0));
        longS c = convert_longS(dx) * convert_longS(128 - Yp) - convert_longS(dy) * convert_longS(128 - Xp) -
                  convert_longS(select((intS)(1), (intS)(0), top_left));
        vstoreS(-dy, 0, edge_a[e]);
        vstoreS(dx, 0, edge_b[e]);
        vstoreS(c, 0, edge_c[e]);
    }

    /* Depth plane through the triangle. */
    longS ax = lx1 - lx0, ay = ly1 - ly0, bx = lx2 - lx0, by = ly2 - ly0;
    floatS det = convert_floatS(ax * by - bx * ay);
    floatS dz1 = Z1 - Z0, dz2 = Z2 - Z0;
    floatS gx = (dz1 * convert_floatS(by) - dz2 * convert_floatS(ay)) / det;
    floatS gy = (dz2 * convert_floatS(ax) - dz1 * convert_floatS(bx)) / det;
    floatS ox = convert_floatS(px0 * 256 + 128 - X0), oy = convert_floatS(py0 * 256 + 128 - Y0);
    /* Per lane: TriSetup's words from min_x to z_dy, the binned path's bounds, whether it is drawn
     * or left to setup_triangle. */
    int box[7][SETUP_LANES], bounds[4][SETUP_LANES], lane_drawn[SETUP_LANES], lane_clipped[SETUP_LANES];
    uint flags[SETUP_LANES];
    vstoreS(px0, 0, box[0]);
    vstoreS(py0, 0, box[1]);
    vstoreS(px1, 0, box[2]);
    vstoreS(py1, 0, box[3]);
    vstoreS(as_intS(Z0 + (gx * ox + gy * oy)), 0, box[4]);
    vstoreS(as_intS(gx * 256.0f), 0, box[5]);
    vstoreS(as_intS(gy * 256.0f), 0, box[6]);
    const uintS lane_flags =
        select((uintS)(CLR_TRI_CULLED), select((uintS)(CLR_TRI_BACKFACE), (uintS)(0), front) | alpha_flags,
               ~culled) |
        select((uintS)(0), (uintS)(CLR_TRI_NONFINITE), nonfinite);
    vstoreS(lane_flags, 0, flags);
    /* store_triangle_setup's compact view of a drawn triangle: empty when blended. */
    const intS blended = (as_intS(lane_flags) & (int)CLR_TRI_BLEND) != 0;
    vstoreS(select(px0, (intS)(CLR_CULLED_BOX_MIN), blended), 0, bounds[0]);
    vstoreS(select(py0, (intS)(CLR_CULLED_BOX_MIN), blended), 0, bounds[1]);
    vstoreS(select(px1, (intS)(CLR_CULLED_BOX_MAX), blended), 0, bounds[2]);
    vstoreS(select(py1, (intS)(CLR_CULLED_BOX_MAX), blended), 0, bounds[3]);
    vstoreS(~culled, 0, lane_drawn);
    vstoreS(clipped, 0, lane_clipped);

    for (int i = 0; i < SETUP_LANES; ++i) {
        uint t = first + i;
        if (lane_clipped[i]) {
            set_up_triangle_with_attributes(t, indices, draws, materials, clip_pos, window_pos, frame,
                                            tri_setup, tri_bounds, tri_attrib);
            continue;
        }
        /* A culled triangle gets its empty bounds and nothing in tri_setup: every kernel that
         * reads a record after this one reads its bounds first, or only records of drawn
         * triangles. Most of a closed mesh is culled (its back half, and at a fine tessellation
         * the many triangles snapped to zero area or covering no pixel centre), and even 20 bytes
         * of a 112-byte slot make the cache read and write back whole lines of it. Readers of
         * whole records have complete_culled_records write the culled ones first. */
        if (!lane_drawn[i]) {
            /* blend_pixels reads the record of every triangle of a blended draw, culled or not:
             * those get setup_triangle's whole record, as one per work-item. */
            if (alpha_flags & CLR_TRI_BLEND)
                set_up_triangle_with_attributes(t, indices, draws, materials, clip_pos, window_pos, frame,
                                                tri_setup, tri_bounds, tri_attrib);
            else
                tri_bounds[t] = CULLED_BOUNDS;
            continue;
        }
        __global int* record = (__global int*)(tri_setup + t);
        /* TriSetup in four vector stores: edge_c, edge_a and edge_b, min_x to vertex[0], the rest. */
        vstore4((long4)(edge_c[0][i], edge_c[1][i], edge_c[2][i], 0), 0, (__global long*)record);
        vstore8(
            (int8)(edge_a[0][i], edge_a[1][i], edge_a[2][i], 0, edge_b[0][i], edge_b[1][i], edge_b[2][i], 0),
            1, record);
        vstore8((int8)(box[0][i], box[1][i], box[2][i], box[3][i], box[4][i], box[5][i], box[6][i],
                       (int)vertex[0][i]),
                2, record);
        vstore4((int4)((int)vertex[1][i], (int)vertex[2][i], (int)d, (int)flags[i]), 6, record);
        tri_bounds[t] = (int4)(bounds[0][i], bounds[1][i], bounds[2][i], bounds[3][i]);
        store_triangle_attributes(t, vertex[0][i], vertex[1][i], vertex[2][i], box[0][i], box[1][i], clip_pos,
                                  frame, tri_attrib);
    }
}
