/* rasterize_lines.cl: segments and points, as OpenGL rasterizes them with line width 1 and point
 * size 1 (no smoothing, no multisampling).
 *
 * setup_lines (one work-item per segment or point) clips a segment in homogeneous space against
 * the near and far planes and the guard band (setup_triangles.cl's planes), snaps its ends to
 * 1/256 pixel as every vertex snaps, and writes its LineSetup, plus the TriSetup and TriAttributes
 * slots of its primitive id that shading reads: the two vertices, and perspective-correct weights
 * along the segment as planes in pixel coordinates. rasterize_lines (one work-item per segment or
 * point) then resolves its fragments into the visibility buffer with the same keys as triangles.
 *
 * The diamond-exit rule (OpenGL 4.6, 14.5.1): a segment from a to b produces the fragments whose
 * open diamond |x - xf| + |y - yf| < 1/2 it meets, except the one holding b, with both ends moved
 * by (-e, -e^2) for an infinitesimal e so no end lies on a diamond's boundary. For an x-major
 * segment (|dx| >= |dy|) a line meets an open diamond exactly when it crosses the diamond's open
 * vertical diagonal, so the fragments are: in each column whose centre xf satisfies
 * min(xa, xb) <= xf < max(xa, xb) (half-open by the shift), the one row whose centre lies within
 * 1/2 of the segment's height there; plus the fragment holding a; minus the fragment holding b.
 * When the height lies exactly between two rows the shift decides: the lower row unless the
 * segment rises (dx dy > 0). y-major segments are the same with x and y exchanged, and the left
 * column on a tie. All of it is exact 64-bit integer arithmetic on the snapped ends.
 *
 * Points: the fragment whose pixel square [px, px + 1) x [py, py + 1) holds the point. */

/* The line or point draw owning item `item` (draws' first items ascend). */
uint find_line_draw(__global const LineDraw* line_draws, uint count, uint item) {
    uint lo = 0, hi = count;
    while (hi - lo > 1) {
        uint mid = (lo + hi) / 2;
        if (line_draws[mid].first_item <= item) lo = mid; else hi = mid;
    }
    return lo;
}

/* Signed distance to a segment clip plane, >= 0 inside: 0 near (z >= -w), 1 far (z <= w), 2..5
 * setup_triangles.cl's guard-band planes. */
float line_clip_distance(float4 c, int plane, float hw, float hh) {
    if (plane == 1) return c.w - c.z;
    return clip_plane_distance(c, plane == 0 ? 0 : plane - 1, hw, hh);
}

/* The builtin, not a < 0 ? -a : a, which LLVM turns into an intrinsic Oclgrind lacks. */
long magnitude(long a) {
    return (long)abs(a);
}

long floor_div(long a, long b) { /* b > 0 */
    long q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

/* The fragment whose diamond holds snapped point (x, y) after the (-e, -e^2) shift: on a diamond's
 * boundary, the point is inside when it lies right of the centre. False when it is in none. */
bool diamond_holding(long x, long y, long* px, long* py) {
    *px = floor_div(x - 1, 256);
    *py = floor_div(y, 256);
    long ex = x - (*px * 256 + 128), ey = y - (*py * 256 + 128);
    long d = magnitude(ex) + magnitude(ey);
    return d < 128 || (d == 128 && ex > 0);
}

__kernel void setup_lines(__global const uint* indices, __global const DrawRecord* draws,
                          __global const MaterialRecord* materials, __global const float* clip_pos,
                          __global const WindowVertex* window_pos, __constant FrameParams* frame,
                          __global const LineDraw* line_draws, uint line_draw_count, uint line_count,
                          __global LineSetup* line_setup, __global TriSetup* tri_setup,
                          __global TriAttributes* tri_attrib) {
    uint i = get_global_id(0);
    if (i >= line_count) return;
    __global const LineDraw* ld = &line_draws[find_line_draw(line_draws, line_draw_count, i)];
    __global const DrawRecord* draw = &draws[ld->draw];
    uint nth = i - ld->first_item; /* within its draw */
    bool point = (draw->flags & CLR_DRAW_POINTS) != 0;
    uint first = draw->src_index_offset + (point ? nth : 2 * nth);
    uint local_a = indices[first], local_b = indices[point ? first : first + 1];
    uint va = draw->dst_vertex_offset + min(local_a, draw->vertex_count - 1);
    uint vb = draw->dst_vertex_offset + min(local_b, draw->vertex_count - 1);

    LineSetup ls;
    ls.x0 = ls.y0 = ls.x1 = ls.y1 = 0;
    ls.z_ref = 1.0f; ls.z_dx = 0.0f; ls.z_dy = 0.0f;
    ls.origin_x = ls.origin_y = 0;
    ls.primitive = draw->dst_triangle_offset + nth;
    ls.flags = CLR_LINE_CULLED | (point ? CLR_LINE_POINT : 0u);
    ls.pad0 = 0;
    /* The slot triangle paths skip (CULLED) and shading reads: vertices, draw, unlit. */
    TriSetup s = culled_tri_setup();
    s.vertex[0] = va; s.vertex[1] = vb; s.vertex[2] = vb;
    s.draw = ld->draw;
    s.flags = CLR_TRI_CULLED | CLR_TRI_LINE;
    tri_setup[ls.primitive] = s;

    __global const MaterialRecord* material = &materials[draw->material];
    bool drawn = local_a < draw->vertex_count && local_b < draw->vertex_count; /* host-validated */
    /* Alpha MASK: a factor below the cutoff discards every fragment (texture and colour only lower it). */
    drawn &= !(material->alpha_mode == CLR_ALPHA_MASK && material->base_color[3] < material->alpha_cutoff);
    WindowVertex wa = window_pos[va], wb = window_pos[vb];
    uint any_outside = wa.outside | wb.outside, all_outside = wa.outside & wb.outside;
    drawn &= !(any_outside & CLR_VERTEX_NONFINITE) && !(all_outside & CLR_VERTEX_FRUSTUM);
    if (point) drawn &= !(wa.outside & (CLR_VERTEX_FRUSTUM | CLR_VERTEX_CLIP | CLR_VERTEX_NO_WINDOW));
    if (!drawn) {
        line_setup[i] = ls;
        return;
    }

    /* The ends: as projected once per vertex, unless one lies beyond the near or far plane or the
     * guard band; then the segment is clipped in clip space, each cut computed from the current
     * ends in this order of planes, and the parameters sa, sb of the new ends along the original
     * segment kept for the attributes. */
    float4 ca = vload4(va, clip_pos), cb = vload4(vb, clip_pos);
    float sa = 0.0f, sb = 1.0f;
    long xa = wa.x, ya = wa.y, xb = wb.x, yb = wb.y;
    float za = wa.z, zb = wb.z;
    const uint needs_clip = CLR_VERTEX_CLIP | CLR_VERTEX_NO_WINDOW | 48u; /* 48: z < -w, z > w */
    if (!point && (any_outside & needs_clip)) {
        float hw = 0.5f * (float)frame->width, hh = 0.5f * (float)frame->height;
        for (int plane = 0; plane < 6; ++plane) {
            float da = line_clip_distance(ca, plane, hw, hh), db = line_clip_distance(cb, plane, hw, hh);
            if (da < 0.0f && db < 0.0f) {
                line_setup[i] = ls;
                return;
            }
            if (da < 0.0f) {
                float t = da / (da - db);
                ca = ca + t * (cb - ca);
                sa = sa + t * (sb - sa);
            } else if (db < 0.0f) {
                float t = db / (db - da);
                cb = cb + t * (ca - cb);
                sb = sb + t * (sa - sb);
            }
        }
        if (!snap_to_window(ca, hw, hh, &xa, &ya, &za) || !snap_to_window(cb, hw, hh, &xb, &yb, &zb)) {
            line_setup[i] = ls;
            return;
        }
    }
    if (!point && xa == xb && ya == yb) { /* zero length: the diamond holding b is the one holding a */
        line_setup[i] = ls;
        return;
    }

    ls.x0 = (int)xa; ls.y0 = (int)ya; ls.x1 = (int)xb; ls.y1 = (int)yb;
    int ox = (int)floor_div(xa, 256), oy = (int)floor_div(ya, 256);
    ls.origin_x = ox;
    ls.origin_y = oy;
    ls.flags &= ~CLR_LINE_CULLED;
    __global TriAttributes* a = &tri_attrib[ls.primitive];
    a->origin_x = ox;
    a->origin_y = oy;
    a->pad0 = a->pad1 = 0;
    if (point) {
        ls.z_ref = za;
        vstore4((float4)(1.0f, 0.0f, 0.0f, 0.0f), 0, a->bary_origin);
        vstore4((float4)(0.0f), 0, a->bary_dx);
        vstore4((float4)(0.0f), 0, a->bary_dy);
        line_setup[i] = ls;
        return;
    }

    /* t(px, py): the pixel centre projected onto the segment in window space, 0 at a, 1 at b, as a
     * plane; depth is linear in t (window space), the attributes perspective-correct in it. */
    float fdx = (float)(xb - xa), fdy = (float)(yb - ya);
    float len2 = fdx * fdx + fdy * fdy;
    float offx = (float)((long)ox * 256 + 128 - xa), offy = (float)((long)oy * 256 + 128 - ya);
    float t_origin = (offx * fdx + offy * fdy) / len2;
    float t_dx = (256.0f * fdx) / len2, t_dy = (256.0f * fdy) / len2;
    float dz = zb - za;
    ls.z_ref = za + dz * t_origin;
    ls.z_dx = dz * t_dx;
    ls.z_dy = dz * t_dy;
    line_setup[i] = ls;

    /* Weights of the two vertices at t: (1 - t) at the clipped end a, t at b, each over its w,
     * with each clipped end's own weights (1 - s, s) of the original vertices. */
    float2 at_a = (float2)(1.0f - sa, sa) / ca.w, at_b = (float2)(1.0f - sb, sb) / cb.w;
    float2 step = at_b - at_a;
    float2 w0 = at_a + t_origin * step, wdx = t_dx * step, wdy = t_dy * step;
    vstore4((float4)(w0.x, w0.y, 0.0f, 0.0f), 0, a->bary_origin);
    vstore4((float4)(wdx.x, wdx.y, 0.0f, wdx.x + wdx.y), 0, a->bary_dx);
    vstore4((float4)(wdy.x, wdy.y, 0.0f, wdy.x + wdy.y), 0, a->bary_dy);
}

/* How a fragment reaches the visibility buffer: one 64-bit atomic min of the key, or the 32-bit
 * pair of passes (minimum depth bits, then the minimum id among fragments at that depth). */
#define LINE_KEY64 0
#define LINE_DEPTH32 1
#define LINE_ID32 2

void line_fragment(const LineSetup* s, long px, long py, int mode, __global ulong* visibility,
                   __global uint* depth32, __global uint* ids32, __constant FrameParams* frame) {
    if (px < 0 || py < 0 || px >= frame->width || py >= frame->height) return;
    float z = s->z_ref + ((float)((int)px - s->origin_x) * s->z_dx + (float)((int)py - s->origin_y) * s->z_dy);
    z = z > 0.0f ? z : 0.0f;
    if (!(z < 1.0f)) return;
    size_t p = (size_t)py * frame->width + (size_t)px;
#ifdef CLR_HAVE_INT64_ATOMICS
    if (mode == LINE_KEY64) atom_min(visibility + p, ((ulong)as_uint(z) << 32) | s->primitive);
#endif
    if (mode == LINE_DEPTH32) atomic_min(depth32 + p, as_uint(z));
    if (mode == LINE_ID32 && as_uint(z) == depth32[p]) atomic_min(ids32 + p, s->primitive);
}

/* Every fragment of segment or point s by the rules above; a fragment may be visited twice (the
 * one holding a), which an atomic min absorbs. */
void draw_line(const LineSetup* s, int mode, __global ulong* visibility, __global uint* depth32,
               __global uint* ids32, __constant FrameParams* frame) {
    if (s->flags & CLR_LINE_CULLED) return;
    if (s->flags & CLR_LINE_POINT) {
        line_fragment(s, floor_div(s->x0, 256), floor_div(s->y0, 256), mode, visibility, depth32, ids32, frame);
        return;
    }
    long xa = s->x0, ya = s->y0, xb = s->x1, yb = s->y1;
    long end_x, end_y, start_x, start_y;
    bool has_end = diamond_holding(xb, yb, &end_x, &end_y);
    if (diamond_holding(xa, ya, &start_x, &start_y) && !(has_end && start_x == end_x && start_y == end_y))
        line_fragment(s, start_x, start_y, mode, visibility, depth32, ids32, frame);

    /* Major axis u, minor axis v. */
    bool x_major = magnitude(xb - xa) >= magnitude(yb - ya);
    long ua = x_major ? xa : ya, va = x_major ? ya : xa;
    long du = (x_major ? xb : yb) - ua, dv = (x_major ? yb : xb) - va;
    long sign = du > 0 ? 1 : -1, cells = 256 * magnitude(du);
    bool upper_on_tie = x_major && sign * dv > 0;
    /* Centres c with min <= 256 c + 128 < max along the major axis. */
    long first = floor_div(min(ua, ua + du) + 127, 256), last = floor_div(max(ua, ua + du) - 129, 256);
    first = max(first, 0L);
    last = min(last, (long)(x_major ? frame->width : frame->height) - 1);
    for (long c = first; c <= last; ++c) {
        /* The segment's minor coordinate at this centre is m / |du|, in 1/256 pixel. */
        long m = sign * (va * du + (c * 256 + 128 - ua) * dv);
        long q = floor_div(m, cells);
        long minor = (m - q * cells != 0 || upper_on_tie) ? q : q - 1;
        long px = x_major ? c : minor, py = x_major ? minor : c;
        if (has_end && px == end_x && py == end_y) continue;
        line_fragment(s, px, py, mode, visibility, depth32, ids32, frame);
    }
}

#ifdef CLR_HAVE_INT64_ATOMICS
__kernel void rasterize_lines(__global const LineSetup* line_setup, uint line_count, __constant FrameParams* frame,
                              __global ulong* visibility) {
    uint i = get_global_id(0);
    if (i >= line_count) return;
    LineSetup s = line_setup[i];
    draw_line(&s, LINE_KEY64, visibility, 0, 0, frame);
}
#endif

/* Without 64-bit atomics: the visibility buffer split into depth and id halves, each line pass
 * with 32-bit atomics, ids of fragments a line moved in front of dropped between them, then
 * pack_visibility (rasterize_atomic.cl) joins the halves again. */
__kernel void split_visibility(__global const ulong* visibility, __constant FrameParams* frame,
                               __global uint* depth32, __global uint* ids32) {
    size_t p = get_global_id(0);
    if (p >= (size_t)frame->width * frame->height) return;
    ulong key = visibility[p];
    depth32[p] = (uint)(key >> 32);
    ids32[p] = (uint)key;
}

__kernel void rasterize_lines_depth32(__global const LineSetup* line_setup, uint line_count,
                                      __constant FrameParams* frame, __global uint* depth32) {
    uint i = get_global_id(0);
    if (i >= line_count) return;
    LineSetup s = line_setup[i];
    draw_line(&s, LINE_DEPTH32, 0, depth32, 0, frame);
}

__kernel void drop_superseded_ids(__global const ulong* visibility, __constant FrameParams* frame,
                                  __global const uint* depth32, __global uint* ids32) {
    size_t p = get_global_id(0);
    if (p >= (size_t)frame->width * frame->height) return;
    if ((uint)(visibility[p] >> 32) != depth32[p]) ids32[p] = CLR_NO_TRIANGLE;
}

__kernel void rasterize_lines_id32(__global const LineSetup* line_setup, uint line_count,
                                   __constant FrameParams* frame, __global uint* depth32, __global uint* ids32) {
    uint i = get_global_id(0);
    if (i >= line_count) return;
    LineSetup s = line_setup[i];
    draw_line(&s, LINE_ID32, 0, depth32, ids32, frame); /* depth32 is only read here */
}
