/* clraster_types.h: the one header shared by the host (C++) and every kernel (OpenCL C).
 *
 * Every struct that crosses the host/device boundary is declared here, with only 32- and 64-bit
 * scalar members in an order that needs no padding, so host and device layouts cannot drift
 * (host/pipeline/pipeline.cpp static_asserts the sizes). The host prepends this file to the kernel
 * sources when it builds the program.
 *
 * Buffers of one frame, who writes (W) and reads (R) them, and their sizes
 * (V = transformed vertices, T = triangles, P = width * height pixels, O = output pixels: with
 * k x k samples per pixel (supersampling) P is the sample grid, k^2 O; otherwise P = O):
 *
 *   positions   float[3 * Vsrc]   host upload      R vertex_transform           object space
 *   normals     float[3 * Vsrc]   host upload      R vertex_transform
 *   skin_joints uint[S]           host upload      R vertex_transform   skinned meshes only: per
 *   skin_weights float[S]         host upload      R vertex_transform   vertex DrawRecord.
 *                                 skin_influences (4 or 8) joint numbers and weights, JOINTS_0/1
 *                                 and WEIGHTS_0/1 in order, from DrawRecord.skin_offset
 *   morph_deltas float[...]       host upload      R vertex_transform   morphed meshes only: per
 *                                 target, per vertex, POSITION then NORMAL displacement (0 where
 *                                 the target has none), and TANGENT's (xyz) for a draw with
 *                                 CLR_DRAW_MORPH_TANGENTS: 6 or 9 floats each, target-major from
 *                                 float DrawRecord.morph_offset
 *   joint_matrices float[16 * J]  host per frame   R vertex_transform   joint world x inverse
 *                                 bind, column-major, DrawRecord.joint_offset onwards per draw
 *   morph_weights float[W]        host per frame   R vertex_transform   one per morph target of
 *                                 each morphed draw, from DrawRecord.morph_weight_offset
 *   texcoords   float[2 * CLR_UV_SLOTS * Vsrc]  host upload  R shade_pixels, rasterize_* (alpha
 *                                                   mask)  UVs of the base colour, emissive,
 *                                                   metallicRoughness, normal and occlusion
 *                                                   slots; only when the scene samples textures
 *   tangents    float[4 * Vsrc]   host upload      R vertex_transform   (only with normal maps)
 *                                                   xyz object space, w = handedness
 *   colors      float[4 * Vsrc]   host upload      R shade_pixels   (only with COLOR_0)
 *   textures    TextureRecord[X]  host upload      R shade_pixels, rasterize_*
 *   texels      uchar[...]        host upload      R shade_pixels, rasterize_*  all mip levels of
 *                                 every record in its TextureRecord.format: 16-bit linear RGBA
 *                                 for sRGB colour (decoded on the host), 8-bit UNORM R, RG or RGBA
 *                                 for linear data; records 8-byte aligned, a multiple of 8 bytes
 *   indices     uint[...]         host upload      R setup_triangles, setup_lines   mesh-local indices:
 *                                 3 per triangle, 2 per line segment, 1 per point
 *   draws       DrawRecord[D]     host upload      R vertex_transform, setup_triangles, shade_pixels
 *   materials   MaterialRecord[M] host upload      R setup_triangles, shade_pixels
 *   lights      LightRecord[L]    host per frame   R shade_pixels
 *   frame       FrameParams[1]    host per frame   R every stage
 *   clip_pos    float[4 * V]      W vertex_transform   R setup_triangles, shade_pixels
 *   world_pos   float[3 * V]      W vertex_transform   R shade_pixels
 *   world_nrm   float[3 * V]      W vertex_transform   R shade_pixels
 *   world_tan   float[4 * V]      W vertex_transform   R shade_pixels   (only with normal maps)
 *                                 morphed, then mat3(world) * tangent (skinned: the blended joint
 *                                 matrix's linear part), w = handedness x sign(det(that matrix))
 *   vtx_light   float[12 * V]     W vertex_transform   R shade_pixels   (flat and Gouraud only)
 *                                 diffuse+ambient RGB and specular RGB, front then back face
 *   window_pos  WindowVertex[V]   W project_vertices (or project_vertex_groups)   R setup_triangles
 *   tri_setup   TriSetup[T]       W setup_triangles (or setup_triangle_groups), setup_lines (line
 *                                 and point slots)   R rasterize_*, shade_pixels   T counts every
 *                                 primitive: the primitive ids of triangles, segments and points
 *                                 in draw order. Of a culled triangle setup_triangle_groups writes
 *                                 nothing (its empty tri_bounds entry says it is culled, and the
 *                                 frame's kernels read that first) unless its draw is blended
 *                                 (blend_pixels reads every record of a blended draw);
 *                                 complete_culled_records writes the others for host readback
 *                                 and count_coverage
 *   tri_attrib  TriAttributes[T]  W setup_triangle_groups or setup_attributes, setup_lines   R shade_pixels,
 *                                 blend_pixels, rasterize_* (alpha test)   barycentric planes; not
 *                                 written for culled triangles, nor the padding
 *   tri_bounds  int4[T]           W setup_triangles*   R count_bins, scatter_bins, rasterize_*   pixel box
 *                                 (min_x, min_y, max_x, max_y) of what the opaque pass draws,
 *                                 empty (1, 1, 0, 0) for culled and blended triangles
 *   visibility  ulong[P]          W rasterize_* (atomic min)  R shade_pixels   cleared to CLR_EMPTY_KEY
 *                                 (rasterize_tiles writes every pixel of its grid once instead: no
 *                                 clear; clear_keys_outside_grid keeps the rest empty)
 * Lines and points (kernels/rasterize_lines.cl; S = segments and points, only when the scene has any):
 *   line_draws  LineDraw[DL]      host upload      R setup_lines   the draws of lines and points
 *   line_setup  LineSetup[S]      W setup_lines        R rasterize_lines*   snapped, clipped ends, depth
 * The binned coverage path (kernels/rasterize_binned.cl; N = tiles, C = bin_grid->chunks):
 *   bin_grid    BinGrid[1]        host per size/rectangle  R count_bins, scan_*, scatter_bins,
 *                                 rasterize_tiles, clear_keys_outside_grid
 *   bin_counts  uint[N * C]       W count_bins (which clears it), scan_bin_chunks, scatter_bins
 *                                 R scan_bin_chunks, scatter_bins   per (chunk, tile), chunk-major
 *   tile_totals uint[N]           W scan_bin_chunks    R scan_tiles
 *   tile_offsets uint[N + 1]      W scan_tiles         R scatter_bins, rasterize_tiles, host (last)
 *   bins        uint[capacity]    W scatter_bins       R rasterize_tiles   triangle indices by tile
 *   color       float[4 * P]      W shade_pixels       R encode_srgb8, host readback (linear light)
 *                                 allocated on first use: frames shaded straight to rgba8 skip it
 *                                 R resolve_samples*   (samples > 1)
 *   rgba8       uchar[4 * O]      W encode_srgb8, resolve_samples_srgb8, shade_*_srgb8,
 *                                 fill_background_srgb8 (outside the shaded rectangle)   R host readback
 *   resolved    float[4 * O]      W resolve_samples    R host readback   (samples > 1 only)
 *   srgb8_codes uint[3328]        host, once       R encode_srgb8, shade_*_srgb8, fill_background_srgb8,
 *                                 resolve_samples_srgb8   exact linear -> sRGB8 code (srgb8_from_linear)
 */
#ifndef CLRASTER_TYPES_H
#define CLRASTER_TYPES_H

#ifdef __OPENCL_VERSION__
typedef uint clr_u32;
typedef int clr_i32;
typedef ulong clr_u64;
typedef long clr_i64;
typedef float clr_f32;
#else
#include <stdint.h>
typedef uint32_t clr_u32;
typedef int32_t clr_i32;
typedef uint64_t clr_u64;
typedef int64_t clr_i64;
typedef float clr_f32;
#endif

/* Fixed point: window coordinates snap to 1/256 pixel (D3D's 16.8 rule, llvmpipe's 8 bits). */
#define CLR_SUBPIXEL_BITS 8
#define CLR_SUBPIXEL_ONE 256
/* Snapped coordinates stay within +-2^21 pixels (2^29 fixed-point units). Edge functions at a
 * pixel centre inside the viewport are then below 2^62 in magnitude, so 64-bit integers never
 * overflow. Geometry beyond it is clipped in homogeneous space against this guard band; the
 * guard-band edges lie far outside any viewport and are dropped. */
#define CLR_GUARD_BAND_PIXELS 2097152.0f /* 2^21 */
#define CLR_GUARD_BAND_CLIP 2096128.0f   /* clip slightly inside it, so rounding stays in range */
#define CLR_MAX_VIEWPORT 16384

/* sRGB8 encoding tables (kernels/raster_common.cl, srgb8_from_linear). */
#define CLR_SRGB8_FIRST_BITS 0x39000000u /* 2^-13: every code below code 1's threshold ~ 2^-12.7 is 0 */
#define CLR_SRGB8_INTERVALS 3328u         /* (bits(1.0f) - bits(2^-13)) >> 15 */

/* Visibility key: (float bits of window depth << 32) | primitive index (triangles, segments and
 * points share one numbering, in draw order, so depth ties go to the primitive drawn first). Depth is >= 0, so its bit
 * pattern orders like the value; an atomic min keeps the nearest fragment and, at equal depth,
 * the lower triangle index: the result does not depend on execution order. */
#define CLR_EMPTY_KEY 0x3F800000FFFFFFFFUL /* depth 1.0 (GL clear value), no triangle */
#define CLR_NO_TRIANGLE 0xFFFFFFFFu

/* The binned coverage path's screen tiles: CLR_TILE_SIZE^2 pixels, one work-item each. Triangles
 * whose pixel box is at most CLR_SMALL_TRIANGLE x CLR_SMALL_TRIANGLE pixels skip the bins on
 * devices with 64-bit atomics: up to 16 atomics cost less than a bin entry (measured on PoCL:
 * sphere:1000000 coverage 17.5 ms with 2, 11.6 with 3, 9.4 with 4). */
#define CLR_SMALL_TRIANGLE 4
#define CLR_FILL_RUN 16 /* pixels of a row per work-item of fill_background_srgb8 */
#define CLR_TILE_SHIFT 3
#define CLR_TILE_SIZE (1 << CLR_TILE_SHIFT)

/* How triangles are binned this frame (host/pipeline/rasterize_binned.cpp). */
typedef struct {
    clr_u32 tiles_x, tiles_y;   /* the grid's tiles: those of the shaded rectangle, or all */
    clr_u32 chunks;             /* triangle chunks, one work-item column in count_bins/scatter_bins */
    clr_u32 chunk_triangles;    /* triangles per chunk (the last may have fewer) */
    clr_u32 capacity;           /* entries the bins buffer holds */
    clr_u32 origin_x, origin_y; /* the screen tile of the grid's first tile (tile x, tile y) */
    clr_u32 bands;              /* parts of the grid's tile rows, one work-item row each */
} BinGrid;

/* DrawRecord.flags */
#define CLR_DRAW_MIRRORED 1u /* det(mat3(world)) < 0: front faces are clockwise */
/* The mesh's normals were generated flat (no NORMAL): its vertices are de-indexed, three per
 * triangle in order, so a posed (skinned or morphed) draw recomputes the face normal from the
 * posed corners instead of moving the rest pose's. */
#define CLR_DRAW_FLAT_NORMALS 2u
#define CLR_DRAW_LINES 4u  /* the draw's primitives are line segments (2 indices each) */
#define CLR_DRAW_POINTS 8u /* ... points (1 index each) */
/* The mesh has TANGENT morph displacements and the scene normal maps: its morph_deltas hold 9
 * floats per target and vertex (POSITION, NORMAL, TANGENT xyz) instead of 6, so meshes without
 * them pay nothing for them. */
#define CLR_DRAW_MORPH_TANGENTS 16u

/* One node instance of one mesh primitive. Transformed vertices and primitives of all draws are
 * laid end to end in draw order; a draw's mesh data may be shared with other draws (instancing).
 * dst_triangle_offset and triangle_count number the draw's primitives: triangles, or segments or
 * points for CLR_DRAW_LINES / CLR_DRAW_POINTS draws. */
typedef struct {
    clr_f32 world[16];         /* object -> world, column-major */
    clr_f32 normal_matrix[12]; /* transpose(inverse(mat3(world))), 3 columns of (x, y, z, 0) */
    clr_u32 src_vertex_offset; /* first vertex of the mesh in positions/normals/texcoords/colors */
    clr_u32 dst_vertex_offset; /* first transformed vertex of this draw */
    clr_u32 vertex_count;
    clr_u32 src_index_offset; /* first index (not triangle) of the mesh in indices */
    clr_u32 dst_triangle_offset;
    clr_u32 triangle_count;
    clr_u32 material;
    clr_u32 flags;
    /* Skinning (skin_influences 0: not skinned; `world` and `normal_matrix` are then ignored). */
    clr_u32 skin_influences;     /* 4 or 8 joints per vertex */
    clr_u32 skin_offset;         /* first entry of the mesh in skin_joints / skin_weights */
    clr_u32 joint_offset;        /* first matrix of this draw in joint_matrices */
    /* Morph targets (morph_targets 0: none). */
    clr_u32 morph_targets;
    clr_u32 morph_offset;        /* first float of the mesh's (target 0, vertex 0) deltas in morph_deltas */
    clr_u32 morph_weight_offset; /* first weight of this draw in morph_weights */
} DrawRecord;

/* MaterialRecord.alpha_mode */
#define CLR_ALPHA_OPAQUE 0u
#define CLR_ALPHA_MASK 1u
#define CLR_ALPHA_BLEND 2u
/* MaterialRecord.flags */
#define CLR_MATERIAL_DOUBLE_SIDED 1u
#define CLR_MATERIAL_UNLIT 2u /* KHR_materials_unlit: colour = base colour, no lighting */

/* UV channels per vertex in `texcoords`, one per material texture slot. */
#define CLR_UV_SLOTS 5

/* One texture reference of a material (glTF textureInfo). */
typedef struct {
    clr_i32 texture; /* index into the TextureRecord table, -1: none */
    clr_u32 channel; /* UV channel in `texcoords`: 0 base colour, 1 emissive, 2 metallicRoughness,
                        3 normal, 4 occlusion (the loader bakes each slot's TEXCOORD_n and
                        KHR_texture_transform; slots with the same UVs share one channel) */
    clr_u32 sample_group; /* slots of this material with the same nonzero group read the same
                             channel of textures of the same size, levels, wraps and filters: they
                             sample the same texels with the same weights (1 + the
                             group's lowest slot; 0: untextured, or a record built
                             without groups) */
} TextureSlot;

typedef struct {
    clr_f32 base_color[4]; /* linear RGBA, baseColorFactor */
    clr_f32 emissive[3];   /* linear RGB, emissiveFactor (x strength) */
    clr_f32 specular;      /* ks, white, from roughness (CONVENTIONS.md) */
    clr_f32 shininess;     /* Blinn-Phong exponent, from roughness */
    clr_f32 roughness;     /* roughnessFactor, for metallicRoughness textures */
    clr_f32 alpha_cutoff;
    clr_u32 alpha_mode;
    clr_u32 flags;
    clr_u32 pad0, pad1, pad2;
    TextureSlot base_color_texture;         /* sRGB RGB, linear alpha */
    TextureSlot emissive_texture;           /* sRGB */
    TextureSlot metallic_roughness_texture; /* linear; roughness in G */
    /* Normal and occlusion maps: set only with scene lighting (and, for the normal map, tangents). */
    TextureSlot normal_texture;    /* linear; tangent-space normal in RGB */
    TextureSlot occlusion_texture; /* linear; occlusion in R */
    clr_f32 normal_scale;          /* normalTexture.scale: X and Y of the map */
    clr_f32 occlusion_strength;    /* ambient x (1 + strength (occlusion - 1)) */
} MaterialRecord;

/* TextureRecord.wrap_* */
#define CLR_WRAP_REPEAT 0u
#define CLR_WRAP_CLAMP 1u
#define CLR_WRAP_MIRROR 2u
/* TextureRecord.min_filter / mag_filter (glTF's sampler filters) */
#define CLR_FILTER_NEAREST 0u
#define CLR_FILTER_LINEAR 1u
#define CLR_FILTER_NEAREST_MIPMAP_NEAREST 2u
#define CLR_FILTER_LINEAR_MIPMAP_NEAREST 3u
#define CLR_FILTER_NEAREST_MIPMAP_LINEAR 4u
#define CLR_FILTER_LINEAR_MIPMAP_LINEAR 5u
#define CLR_MAX_MIP_LEVELS 16 /* textures up to 32768 texels a side */

/* TextureRecord.format: how its texels are stored (host/scene/textures.h chooses). */
#define CLR_TEXELS_RGBA16 0u /* 16-bit linear RGBA, 8 bytes: sRGB colour decoded on the host */
#define CLR_TEXELS_RGBA8 1u  /* 8-bit UNORM RGBA, 4 bytes: linear data */
#define CLR_TEXELS_RG8 2u    /* 8-bit UNORM, 2 bytes: channels first_channel and the next */
#define CLR_TEXELS_R8 3u     /* 8-bit UNORM, 1 byte: channel first_channel */

/* One texture and its mip chain in the shared `texels` buffer (rows top first as in the image
 * file, so v = 0 is the first row, as glTF defines). Channels a format does not store read 0: the
 * host stores every channel some material slot reads from the record. */
typedef struct {
    clr_u32 level_offset[CLR_MAX_MIP_LEVELS]; /* first texel of each level, counted in texels of
                                                 this record's format from the buffer's start */
    clr_i32 width, height;                    /* level 0 */
    clr_u32 levels;
    clr_u32 wrap_s, wrap_t;
    clr_u32 min_filter, mag_filter;
    clr_u32 srgb;          /* 1: the image's RGB was sRGB-encoded (its texels hold the decoded values) */
    clr_u32 format;        /* CLR_TEXELS_* */
    clr_u32 first_channel; /* the RGBA channel (0..3) of the first stored byte: R8 and RG8 */
} TextureRecord;

/* LightRecord.type */
#define CLR_LIGHT_DIRECTIONAL 0u
#define CLR_LIGHT_POINT 1u
#define CLR_LIGHT_SPOT 2u

typedef struct {
    clr_f32 position[3];  /* world space (point, spot) */
    clr_u32 type;
    clr_f32 direction[3]; /* unit vector from the surface towards the light (directional), or the
                             spot's axis pointing away from the light (spot) */
    clr_f32 range;        /* 0: unlimited; else KHR_lights_punctual's smooth window */
    clr_f32 radiance[3];  /* colour x intensity, linear */
    clr_f32 cos_inner;    /* spot cone */
    clr_f32 cos_outer;
    clr_f32 attenuation[3]; /* kc, kl, kq: each term divided by kc + kl c + kq c^2 */
} LightRecord;

/* FrameParams.shading_mode */
#define CLR_SHADING_FLAT 0u    /* per-vertex lighting of the provoking (first) vertex */
#define CLR_SHADING_GOURAUD 1u /* per-vertex lighting, interpolated */
#define CLR_SHADING_PHONG 2u   /* normals interpolated, lighting per fragment */
/* FrameParams.filter_min when the samplers' own filters apply */
#define CLR_FILTER_FROM_SAMPLER 0xFFFFFFFFu

/* Everything per frame. Fields marked (runtime) are what a general program reads; a program
 * specialised for a scene has them as build options instead (host/pipeline/specialization.cpp). */
typedef struct {
    clr_f32 view_proj[16]; /* world -> clip, column-major */
    clr_f32 eye[3];        /* world-space camera position (for V and H) */
    clr_i32 width;
    clr_f32 view_dir[3];   /* -forward, used for V when orthographic */
    clr_i32 height;
    clr_f32 background[3]; /* linear RGB of the clear colour */
    clr_f32 ambient;       /* ambient factor: La = ambient * base colour */
    clr_u32 light_count;   /* (runtime) */
    clr_u32 triangle_count;
    clr_u32 draw_count;
    clr_u32 vertex_count;
    clr_u32 orthographic;
    clr_u32 shading_mode;  /* (runtime) CLR_SHADING_* */
    clr_u32 specular;      /* (runtime) 0: Lambert only */
    clr_u32 filter_min;    /* (runtime) CLR_FILTER_* or CLR_FILTER_FROM_SAMPLER */
    clr_u32 filter_mag;
    clr_u32 blend_count;   /* triangles in the blend list (alpha BLEND, back to front) */
    clr_u32 scene_lighting; /* (runtime) vertex colours, emissive, unlit, blending */
    clr_u32 vertex_colors;  /* (runtime) the colors buffer holds COLOR_0 */
    clr_u32 normal_maps;    /* (runtime) tangents are uploaded and transformed into world_tan */
    clr_u32 pad_normal_maps;
} FrameParams;

/* WindowVertex.outside: where a clip-space vertex lies. */
#define CLR_VERTEX_FRUSTUM 63u          /* bits 0-5: x < -w, x > w, y < -w, y > w, z < -w, z > w */
#define CLR_VERTEX_CLIP_NEAR 64u        /* bits 6-10: beyond the clip planes of setup_triangles.cl */
#define CLR_VERTEX_CLIP (31u << 6)      /* (near, then the four guard-band planes) */
#define CLR_VERTEX_NO_WINDOW (1u << 11) /* w <= 0 or a non-finite window position */
#define CLR_VERTEX_NONFINITE (1u << 12) /* a NaN or infinite clip coordinate */

/* One transformed vertex in window space (project_vertices). */
typedef struct {
    clr_i32 x, y;    /* snapped window position, 1/256 pixel (valid without NO_WINDOW) */
    clr_f32 z;       /* window depth */
    clr_u32 outside; /* CLR_VERTEX_* */
} WindowVertex;

/* TriSetup.flags */
#define CLR_TRI_CULLED 1u    /* back-facing, degenerate, non-finite, outside, or no pixel centre */
#define CLR_TRI_BACKFACE 2u  /* visible back face of a double-sided material: negate the normal */
#define CLR_TRI_CLIPPED 4u   /* clipped against the near plane or the guard band */
#define CLR_TRI_NONFINITE 8u /* culled because a vertex was NaN or Inf */
#define CLR_TRI_ALPHA_TEST 16u /* alpha MASK with a texture: test each fragment in coverage */
#define CLR_TRI_BLEND 32u      /* alpha BLEND: drawn by blend_pixels, not the opaque pass */
#define CLR_TRI_LINE 64u       /* the slot of a segment or point (setup_lines): CULLED for every
                                  triangle path, shaded unlit from its two-vertex planes */

/* The per-triangle record triangle setup writes. Edges are oriented counter-clockwise in window
 * coordinates (y up), so a pixel (px, py) is covered when every edge function
 *     E_i = edge_c[i] + 256 * (edge_a[i] * px + edge_b[i] * py)
 * is >= 0; E_i is the exact 64-bit cross product at the pixel centre (px + 0.5, py + 0.5) in
 * 1/256-pixel units, with -1 folded into edge_c for edges that are not top or left (fill rule).
 * Unused edges (a = b = 0, c = 0) always pass. A clipped triangle has up to four edges: the
 * clipped parts of its three edges and the near-plane edge. */
typedef struct {
    clr_i64 edge_c[4];
    clr_i32 edge_a[4];
    clr_i32 edge_b[4];
    clr_i32 min_x, min_y, max_x, max_y; /* pixels whose centres may be covered, clamped to the
                                           viewport; min_x > max_x when culled */
    clr_f32 z_ref;                      /* window depth at the centre of pixel (min_x, min_y) */
    clr_f32 z_dx, z_dy;                 /* its change per pixel in x and y */
    clr_u32 vertex[3];                  /* transformed-vertex indices (provoking vertex first) */
    clr_u32 draw;
    clr_u32 flags;
} TriSetup;

/* A culled triangle's record: its vertex, draw and flags, and in every other member what
 * complete_culled_tri_setup writes. Triangle and line setup start from it on the device;
 * setup_triangle_groups writes no record for a triangle it culls, and complete_culled_records
 * writes them before any reader of arbitrary records (readback, coverage counts), so a record read
 * back is the same whichever setup kernel wrote it. */
/* The empty pixel box of a culled triangle (min > max), in its record and its tri_bounds entry. */
#define CLR_CULLED_BOX_MIN 1
#define CLR_CULLED_BOX_MAX 0

/* Zero edges, the empty box, depth 1 with no slope: all of a culled record but vertex, draw and
 * flags. */
static inline void complete_culled_tri_setup(TriSetup* s) {
    for (int e = 0; e < 4; ++e) {
        s->edge_c[e] = 0;
        s->edge_a[e] = 0;
        s->edge_b[e] = 0;
    }
    s->min_x = CLR_CULLED_BOX_MIN;
    s->min_y = CLR_CULLED_BOX_MIN;
    s->max_x = CLR_CULLED_BOX_MAX;
    s->max_y = CLR_CULLED_BOX_MAX;
    s->z_ref = 1.0f;
    s->z_dx = 0.0f;
    s->z_dy = 0.0f;
}

/* The perspective-correct barycentrics of one triangle as planes in pixel coordinates, set up once
 * per triangle (kernels/setup_attributes.cl). At pixel (px, py), with dx = px - origin_x and
 * dy = py - origin_y, the unnormalised weights are
 *     w_i = (bary_origin[i] + bary_dx[i] dx) + bary_dy[i] dy      (i = 0, 1, 2)
 * and b_i = w_i / (w_0 + w_1 + w_2). [3] of bary_dx and bary_dy is the sum over i, so the screen
 * derivatives (texture LOD) are d b_i / dx = (bary_dx[i] - b_i bary_dx[3]) / sum(w), and in y.
 * The origin is the triangle's first pixel (min_x, min_y): offsets stay small, weights exact to a
 * few roundings wherever the triangle is. */
typedef struct {
    clr_f32 bary_dx[4];
    clr_f32 bary_dy[4];
    clr_f32 bary_origin[4]; /* [3] unused */
    clr_i32 origin_x, origin_y;
    clr_u32 pad0, pad1;
} TriAttributes;

/* A draw of segments or points, for setup_lines, which numbers the scene's segments and points
 * compactly (first_item) and finds each one's draw by binary search. */
typedef struct {
    clr_u32 draw;       /* DrawRecord index */
    clr_u32 first_item; /* its first segment or point in line_setup */
    clr_u32 pad0, pad1;
} LineDraw;

/* LineSetup.flags */
#define CLR_LINE_CULLED 1u /* nothing drawn: outside, clipped away, zero length, non-finite */
#define CLR_LINE_POINT 2u  /* a point: covers pixel (x0 >> 8, y0 >> 8) */

/* One segment (or point) after clipping in homogeneous space and snapping to 1/256 pixel, as
 * rasterize_lines draws it: from (x0, y0) to (x1, y1) with OpenGL's diamond-exit rule. Depth is
 * linear in window space along the segment, a plane in pixel coordinates evaluated like a
 * triangle's: z(px, py) = z_ref + ((px - origin_x) z_dx + (py - origin_y) z_dy), clamped at 0. */
typedef struct {
    clr_i32 x0, y0, x1, y1;
    clr_f32 z_ref, z_dx, z_dy;
    clr_i32 origin_x, origin_y; /* the pixel holding (x0, y0) */
    clr_u32 primitive;          /* its primitive id (the visibility key's low bits) */
    clr_u32 flags;
    clr_u32 pad0;
} LineSetup;

/* The buffers every surface-reading kernel (shading, blending, the alpha test in coverage) takes
 * first, in this order, defined once: X(qualifiers, element type, name) for each, S() between
 * two. kernels/surface.cl expands it into the SurfaceInputs struct, the SURFACE_PARAMS parameter
 * list and the SURFACE_INPUTS initialiser; host/pipeline/pipeline.cpp into set_surface_args, which
 * passes the Pipeline member of the same name. Adding a buffer is one line here (and the member). */
#define CLR_SURFACE_BUFFERS(X, S)                    \
    X(__global const, TriSetup, tri_setup) S()       \
    X(__global const, TriAttributes, tri_attrib) S() \
    X(__global const, DrawRecord, draws) S()         \
    X(__global const, MaterialRecord, materials) S() \
    X(__global const, float, clip_pos) S()           \
    X(__global const, float, world_pos) S()          \
    X(__global const, float, world_nrm) S()          \
    X(__global const, float, world_tan) S()          \
    X(__global const, float, vtx_light) S()          \
    X(__global const, float, texcoords) S()          \
    X(__global const, float, colors) S()             \
    X(__global const, TextureRecord, textures) S()   \
    X(__global const, uchar, texels) S()             \
    X(__global const, LightRecord, lights) S()       \
    X(__constant, FrameParams, frame)
#define CLR_LIST_COMMA() ,
#define CLR_LIST_NOTHING()

#endif
