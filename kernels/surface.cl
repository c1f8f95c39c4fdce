/* surface.cl: what a pixel of a triangle looks like, shared by shading, blending and the alpha
 * test in coverage: perspective-correct barycentrics with their screen derivatives, the material's
 * base colour (factor x texture x vertex colour), and the lit colour.
 *
 * Build options (host/pipeline/specialization.cpp) compile in only what a scene needs:
 *   CLR_TEXTURES            texture slots are sampled
 *   CLR_USE_VERTEX_COLORS   COLOR_0 multiplies the base colour
 *   CLR_USE_EMISSIVE        emissive factor and texture are added
 *   CLR_NORMAL_MAPS         normal maps perturb the normal (world_tan holds tangents)
 *   CLR_SHADING_MODE        CLR_SHADING_FLAT / GOURAUD / PHONG
 *   CLR_GENERAL             one program for every scene: the FrameParams fields marked (runtime)
 *                           decide, and every feature above is compiled in. */

#ifdef CLR_SHADING_MODE
#define SHADING_MODE(frame) CLR_SHADING_MODE
#else
#define SHADING_MODE(frame) ((frame)->shading_mode)
#endif
/* Vertex colours, emissive, unlit and blending follow the scene only with --light scene; the
 * headlight reproduces CONVENTIONS.md, which ignores them. */
#ifdef CLR_GENERAL
#define SCENE_LIGHTING(frame) ((frame)->scene_lighting != 0)
#define VERTEX_COLORS(frame) ((frame)->vertex_colors != 0)
#else
#define SCENE_LIGHTING(frame) 1
#define VERTEX_COLORS(frame) 1
#endif

/* Every buffer a surface evaluation may read (unused ones are 16-byte placeholders), from the one
 * list in clraster_types.h. */
#define SURFACE_MEMBER(qualifiers, type, name) qualifiers type* name;
typedef struct {
    CLR_SURFACE_BUFFERS(SURFACE_MEMBER, CLR_LIST_NOTHING)
} SurfaceInputs;

/* One triangle at one pixel centre. */
typedef struct {
    uint3 v;                /* transformed vertices */
    uint3 src;              /* the same vertices in the mesh's attribute arrays */
    float3 b, db_dx, db_dy; /* barycentrics and their change per pixel */
    __global const DrawRecord* draw;
    __global const MaterialRecord* material;
    uint flags;
} Fragment;

/* The triangle's vertices, draw and material, without barycentrics. */
Fragment fragment_of(const SurfaceInputs* in, uint t) {
    Fragment f;
    __global const TriSetup* s = &in->tri_setup[t];
    f.v = (uint3)(s->vertex[0], s->vertex[1], s->vertex[2]);
    f.flags = s->flags;
    f.draw = &in->draws[s->draw];
    f.material = &in->materials[f.draw->material];
    f.src = f.v - (uint3)(f.draw->dst_vertex_offset) + (uint3)(f.draw->src_vertex_offset);
    return f;
}

/* Perspective-correct barycentrics at a pixel from the triangle's planes (setup_attributes.cl),
 * and their derivatives d(w_i / S) = (dw_i - b_i dS) / S. */
Fragment fragment_at(const SurfaceInputs* in, uint t, int px, int py) {
    Fragment f = fragment_of(in, t);
    __global const TriAttributes* a = &in->tri_attrib[t];
    float4 ox = vload4(0, a->bary_dx), oy = vload4(0, a->bary_dy);
    float dx = (float)(px - a->origin_x), dy = (float)(py - a->origin_y);
    float3 w = (vload4(0, a->bary_origin).xyz + ox.xyz * dx) + oy.xyz * dy;
    float inv_sum = 1.0f / ((w.x + w.y) + w.z);
    f.b = w * inv_sum;
#ifdef CLR_TEXTURES
    /* Only texture filtering needs the derivatives (mip level). */
    f.db_dx = (ox.xyz - f.b * ox.w) * inv_sum;
    f.db_dy = (oy.xyz - f.b * oy.w) * inv_sum;
#endif
    return f;
}

/* The same barycentrics straight from clip space (Olano & Greer 1997: the weight of vertex i is
 * f_i = (x_ndc, y_ndc, 1) . (r_j x r_k) with r = (x, y, w), normalised by their sum), for the alpha
 * test in coverage, which runs before setup_attributes' planes exist and must decide every pixel
 * the same way on every coverage path. */
Fragment fragment_from_clip(const SurfaceInputs* in, uint t, int px, int py) {
    Fragment f = fragment_of(in, t);
    __constant FrameParams* frame = in->frame;
    float sx = 2.0f / (float)frame->width, sy = 2.0f / (float)frame->height;
    float3 p = (float3)(((float)px + 0.5f) * sx - 1.0f, ((float)py + 0.5f) * sy - 1.0f, 1.0f);
    float4 c0 = vload4(f.v.x, in->clip_pos), c1 = vload4(f.v.y, in->clip_pos),
           c2 = vload4(f.v.z, in->clip_pos);
    float3 r0 = (float3)(c0.x, c0.y, c0.w), r1 = (float3)(c1.x, c1.y, c1.w), r2 = (float3)(c2.x, c2.y, c2.w);
    float3 k0 = cross(r1, r2), k1 = cross(r2, r0), k2 = cross(r0, r1);
    float3 w = (float3)(dot(p, k0), dot(p, k1), dot(p, k2));
    float inv_sum = 1.0f / (w.x + w.y + w.z);
    f.b = w * inv_sum;
#ifdef CLR_TEXTURES
    float3 dx = (float3)(k0.x, k1.x, k2.x), dy = (float3)(k0.y, k1.y, k2.y);
    f.db_dx = (dx - f.b * (dx.x + dx.y + dx.z)) * (inv_sum * sx);
    f.db_dy = (dy - f.b * (dy.x + dy.y + dy.z)) * (inv_sum * sy);
#endif
    return f;
}

#ifdef CLR_TEXTURES
/* A texture slot sampled at the fragment. UVs are shifted by an even integer taken from the first
 * vertex before interpolating, so coordinates far outside [0, 1] keep their fraction exactly;
 * repeat and mirrored repeat are unchanged by the shift, clamp adds it back. */
float4 sample_slot(const SurfaceInputs* in, const Fragment* f, __global const TextureSlot* slot) {
    uint channel = slot->channel * 2, stride = 2 * CLR_UV_SLOTS;
    float2 uv[3] = {vload2(0, in->texcoords + stride * f->src.x + channel),
                    vload2(0, in->texcoords + stride * f->src.y + channel),
                    vload2(0, in->texcoords + stride * f->src.z + channel)};
    float2 shift = 2.0f * floor(0.5f * uv[0]);
    for (int i = 0; i < 3; ++i) uv[i] -= shift;
    float2 at = uv[0] * f->b.x + uv[1] * f->b.y + uv[2] * f->b.z;
    float2 d_dx = uv[0] * f->db_dx.x + uv[1] * f->db_dx.y + uv[2] * f->db_dx.z;
    float2 d_dy = uv[0] * f->db_dy.x + uv[1] * f->db_dy.y + uv[2] * f->db_dy.z;
    __global const TextureRecord* tex = &in->textures[slot->texture];
    if (tex->wrap_s == CLR_WRAP_CLAMP) at.x += shift.x;
    if (tex->wrap_t == CLR_WRAP_CLAMP) at.y += shift.y;
    return sample_texture_lod(in->texels, tex, at.x, at.y, texture_lod(tex, d_dx, d_dy), in->frame);
}
#endif

/* baseColorFactor x baseColorTexture x COLOR_0, linear RGBA. */
float4 base_color_at(const SurfaceInputs* in, const Fragment* f) {
    float4 base = vload4(0, f->material->base_color);
#ifdef CLR_TEXTURES
    if (f->material->base_color_texture.texture >= 0)
        base *= sample_slot(in, f, &f->material->base_color_texture);
#endif
#ifdef CLR_USE_VERTEX_COLORS
    if (VERTEX_COLORS(in->frame)) {
        __global const float* c = in->colors;
        base *= vload4(f->src.x, c) * f->b.x + vload4(f->src.y, c) * f->b.y + vload4(f->src.z, c) * f->b.z;
    }
#endif
    return base;
}

float3 interpolate3(__global const float* a, uint3 v, float3 b) {
    return vload3(v.x, a) * b.x + vload3(v.y, a) * b.y + vload3(v.z, a) * b.z;
}

#if defined(CLR_NORMAL_MAPS) && defined(CLR_TEXTURES)
/* The normal map's unit normal at the fragment, for the front face's unit normal n: the texel's
 * linear RGB mapped from [0, 1] to [-1, 1], X and Y times normalTexture.scale, in the frame of the
 * interpolated tangent made perpendicular to n, the bitangent cross(n, t) * w, and n. Without a
 * usable tangent or result, n itself. */
float3 mapped_normal(const SurfaceInputs* in, const Fragment* f, float3 n) {
    __global const float* wt = in->world_tan;
    float4 t4 = vload4(f->v.x, wt) * f->b.x + vload4(f->v.y, wt) * f->b.y + vload4(f->v.z, wt) * f->b.z;
    float3 t = t4.xyz - n * dot(n, t4.xyz);
    float tl = length(t);
    if (!(tl > 1e-20f) || !isfinite(tl)) return n;
    t *= 1.0f / tl;
    float3 b = cross(n, t) * (t4.w < 0.0f ? -1.0f : 1.0f);
    float4 texel = sample_slot(in, f, &f->material->normal_texture);
    float scale = f->material->normal_scale;
    float3 m =
        (float3)((2.0f * texel.x - 1.0f) * scale, (2.0f * texel.y - 1.0f) * scale, 2.0f * texel.z - 1.0f);
    float3 p = (t * m.x + b * m.y) + n * m.z;
    float pl = length(p);
    return pl > 1e-20f && isfinite(pl) ? p * (1.0f / pl) : n;
}
#endif

#ifdef CLR_TEXTURES
/* The occlusion map's factor on the ambient term: 1 + strength (R - 1). */
float occlusion_at(const SurfaceInputs* in, const Fragment* f) {
    __global const MaterialRecord* material = f->material;
    if (!SCENE_LIGHTING(in->frame) || material->occlusion_texture.texture < 0) return 1.0f;
    return 1.0f + material->occlusion_strength * (sample_slot(in, f, &material->occlusion_texture).x - 1.0f);
}
#endif

/* The lit, linear colour of a fragment with base colour `base`. */
float3 shade_fragment(const SurfaceInputs* in, const Fragment* f, float4 base) {
    __constant FrameParams* frame = in->frame;
    __global const MaterialRecord* material = f->material;
    if (f->flags & CLR_TRI_LINE) return base.xyz; /* lines and points are unlit */
#ifdef CLR_GENERAL
    if (SCENE_LIGHTING(frame) && (material->flags & CLR_MATERIAL_UNLIT)) return base.xyz;
#elif defined(CLR_UNLIT)
    if (material->flags & CLR_MATERIAL_UNLIT) return base.xyz;
#endif
    float ks = material->specular;
    float3 color;
    bool back = (f->flags & CLR_TRI_BACKFACE) != 0;
    float ambient = frame->ambient;
#ifdef CLR_TEXTURES
    ambient *= occlusion_at(in, f);
#endif
    if (SHADING_MODE(frame) == CLR_SHADING_PHONG) {
        float3 pos = interpolate3(in->world_pos, f->v, f->b);
        float3 n = interpolate3(in->world_nrm, f->v, f->b);
        float nl = length(n);
        if (!(nl > 1e-20f) || !isfinite(nl)) {
            /* Zero or broken normals: the geometric normal of the front face instead. */
            float3 p0 = vload3(f->v.x, in->world_pos);
            n = cross(vload3(f->v.y, in->world_pos) - p0, vload3(f->v.z, in->world_pos) - p0);
            nl = length(n);
            if (f->draw->flags & CLR_DRAW_MIRRORED) n = -n;
        }
        n = nl > 0.0f ? n * (1.0f / nl) : (float3)(0.0f, 0.0f, 1.0f);
#if defined(CLR_NORMAL_MAPS) && defined(CLR_TEXTURES)
        /* The map perturbs the front face's normal; a back face sees the result negated. */
        if (material->normal_texture.texture >= 0) n = mapped_normal(in, f, n);
#endif
        if (back) n = -n;
        float shininess = material->shininess;
#ifdef CLR_TEXTURES
        if (SCENE_LIGHTING(frame) && material->metallic_roughness_texture.texture >= 0) {
            /* roughness = factor x G of the metallicRoughness texture, then CONVENTIONS.md's mapping */
            float r = clamp(material->roughness * sample_slot(in, f, &material->metallic_roughness_texture).y,
                            0.0f, 1.0f);
            ks = 0.04f * (1.0f - r);
            shininess = clamp(2.0f / fmax(r * r * r * r, 1e-8f) - 2.0f, 1.0f, 10000.0f);
        }
#endif
        float3 diffuse, specular;
        accumulate_lights(in->lights, frame, n, pos, view_direction(frame, pos, n), shininess, &diffuse,
                          &specular);
        color = base.xyz * (ambient + diffuse) + ks * specular;
    } else {
        /* Per-vertex lighting from vertex_transform: (ambient + diffuse, specular) for the front
         * and the back face; flat takes the provoking vertex's, Gouraud interpolates. */
        uint side = back ? 6 : 0;
        float3 diffuse, specular;
        if (SHADING_MODE(frame) == CLR_SHADING_FLAT) {
            diffuse = vload3(0, in->vtx_light + 12 * f->v.x + side);
            specular = vload3(0, in->vtx_light + 12 * f->v.x + side + 3);
        } else {
            __global const float* l = in->vtx_light + side;
            diffuse = vload3(0, l + 12 * f->v.x) * f->b.x + vload3(0, l + 12 * f->v.y) * f->b.y +
                      vload3(0, l + 12 * f->v.z) * f->b.z;
            specular = vload3(0, l + 12 * f->v.x + 3) * f->b.x + vload3(0, l + 12 * f->v.y + 3) * f->b.y +
                       vload3(0, l + 12 * f->v.z + 3) * f->b.z;
        }
        /* The stored sums hold the unoccluded ambient: replace it (exactly 0 without occlusion). */
        color = base.xyz * (diffuse + (ambient - frame->ambient)) + ks * specular;
    }
#ifdef CLR_USE_EMISSIVE
    if (SCENE_LIGHTING(frame)) {
        float3 emissive = vload3(0, material->emissive);
#ifdef CLR_TEXTURES
        if (material->emissive_texture.texture >= 0)
            emissive *= sample_slot(in, f, &material->emissive_texture).xyz;
#endif
        color += emissive;
    }
#endif
    /* Linear output stays finite for EXR however bright the lights (fmax also drops NaN). */
    return fmin(fmax(color, 0.0f), 3.0e38f);
}

/* The buffers every surface-reading kernel takes first (host: set_surface_args), and the
 * SurfaceInputs built from them inside the kernel. */
#define SURFACE_PARAM(qualifiers, type, name) qualifiers type* name
#define SURFACE_NAME(qualifiers, type, name) name
#define SURFACE_PARAMS CLR_SURFACE_BUFFERS(SURFACE_PARAM, CLR_LIST_COMMA)
#define SURFACE_INPUTS \
    { CLR_SURFACE_BUFFERS(SURFACE_NAME, CLR_LIST_COMMA) }

/* Alpha MASK with a texture or vertex colours: does the fragment survive the alpha test? */
bool alpha_test_passes(const SurfaceInputs* in, uint t, int px, int py) {
    Fragment f = fragment_from_clip(in, t, px, py);
    return base_color_at(in, &f).w >= f.material->alpha_cutoff;
}
