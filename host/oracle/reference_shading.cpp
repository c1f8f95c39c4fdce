// reference_shading.cpp: the oracle's fragments, lighting and shading (see reference_shading.h).
#include "oracle/reference_shading.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "oracle/reference_float.h"

namespace clr {

namespace {

// Linear colour as the pipeline stores it: clamped to [0, 3e38], NaN to 0.
double clamp_linear(double c) {
    return c > 0.0 ? std::min(c, 3.0e38) : 0.0;
}

glm::dvec3 load3(const std::vector<float>& a, size_t i) {
    return glm::dvec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
}

// The direction towards `light` from p and its attenuation (KHR_lights_punctual's range window
// and cone; attenuation 1 / (kc + kl c + kq c^2), floored so a light at the surface stays finite).
double light_direction(const ReferenceLight& light, const glm::dvec3& p, const glm::dvec3& n, glm::dvec3* l) {
    if (light.type == CLR_LIGHT_DIRECTIONAL) {
        *l = light.direction;
        return 1.0;
    }
    glm::dvec3 to_light = light.position - p;
    double c = glm::length(to_light);
    *l = c > 0.0 ? to_light / c : n;  // a light exactly at the surface lights it head-on
    const glm::dvec3& k = light.attenuation;
    double attenuation = 1.0 / std::max(k.x + k.y * c + k.z * c * c, 1e-6);
    if (light.range > 0.0) {
        double r = c / light.range;
        attenuation *= std::clamp(1.0 - r * r * r * r, 0.0, 1.0);  // KHR_lights_punctual's window
    }
    if (light.type == CLR_LIGHT_SPOT) {
        double cd = glm::dot(light.direction, -*l);
        double cone =
            std::clamp((cd - light.cos_outer) / std::max(light.cos_inner - light.cos_outer, 1e-4), 0.0, 1.0);
        attenuation *= cone * cone;
    }
    return attenuation;
}

// Sum over the lights of radiance x attenuation x max(n.l, 0) (diffuse) and of radiance x
// attenuation x max(n.h, 0)^s where n.l > 0 (specular): CONVENTIONS.md's Blinn-Phong terms.
void accumulate_lights(const ReferenceShadingState& s, const glm::dvec3& n, const glm::dvec3& p,
                       const glm::dvec3& view, double shininess, glm::dvec3* diffuse, glm::dvec3* specular) {
    *diffuse = *specular = glm::dvec3(0.0);
    for (const ReferenceLight& light : s.lights) {
        glm::dvec3 l;
        glm::dvec3 radiance = light.radiance * light_direction(light, p, n, &l);
        double ndl = glm::dot(n, l);
        *diffuse += radiance * std::max(ndl, 0.0);
        if (s.specular && ndl > 0.0) {
            glm::dvec3 h = l + view;
            double hl = glm::length(h);
            h = hl > 0.0 ? h / hl : n;
            *specular += radiance * std::pow(std::max(glm::dot(n, h), 0.0), shininess);
        }
    }
}

glm::dvec3 view_direction(const ReferenceShadingState& s, const glm::dvec3& p, const glm::dvec3& n) {
    if (s.orthographic) return s.view_dir;
    glm::dvec3 v = s.eye - p;
    double vl = glm::length(v);
    return vl > 0.0 ? v / vl : n;
}

// UV of channel `channel` at the fragment and its change per pixel.
void fragment_uv(const ReferenceShadingState& s, const ReferenceFragment& f, int channel, glm::dvec2* uv,
                 glm::dvec2* d_dx, glm::dvec2* d_dy, double* error) {
    const DrawRecord& draw = s.draws[f.draw];
    *uv = *d_dx = *d_dy = glm::dvec2(0.0);
    std::array<glm::dvec2, 3> t;
    for (size_t i = 0; i < 3; ++i) {
        size_t src = size_t(f.vertex[i]) - draw.dst_vertex_offset + draw.src_vertex_offset;
        const size_t at = 2 * CLR_UV_SLOTS * src + 2 * size_t(channel);
        t[i] = glm::dvec2(s.texcoords[at], s.texcoords[at + 1]);
        *uv += f.b[int(i)] * t[i];
        *d_dx += f.db_dx[int(i)] * t[i];
        *d_dy += f.db_dy[int(i)] * t[i];
    }
    // The kernel's UV error: b_error times each vertex's UV (after its shift by an even integer
    // taken from the first vertex, which leaves them within the triangle's UV extent + 2), plus
    // about four roundings of the interpolation and of reducing and scaling the coordinate.
    glm::dvec2 shift = 2.0 * glm::floor(0.5 * t[0]);
    double extent = 0.0;
    for (const glm::dvec2& ti : t) extent += std::max(std::abs(ti.x - shift.x), std::abs(ti.y - shift.y));
    *error = f.b_error * extent + 8.0 * kFloatRoundoff * (extent + 1.0);
}

glm::dvec4 sample_slot(const ReferenceShadingState& s, const ReferenceFragment& f, int texture, int channel,
                       glm::dvec2 uv_offset = glm::dvec2(0.0), double lod_offset = 0.0) {
    glm::dvec2 uv, d_dx, d_dy;
    double error;
    fragment_uv(s, f, channel, &uv, &d_dx, &d_dy, &error);
    const ReferenceTexture& tex = s.textures[size_t(texture)];
    glm::dvec2 size(tex.levels[0].width, tex.levels[0].height);
    double rho = std::max(glm::length(d_dx * size), glm::length(d_dy * size));
    uv += uv_offset;
    return reference_sample(tex, uv.x, uv.y, std::log2(rho) + lod_offset, s.filter_min, s.filter_mag);
}

// The normal map's unit normal for the front face's unit normal n (kernels/surface.cl's
// mapped_normal): the texel's RGB in [-1, 1], X and Y scaled, in the frame of the interpolated
// tangent made perpendicular to n, the bitangent cross(n, t) * w, and n.
glm::dvec3 mapped_normal(const ReferenceShadingState& s, const ReferenceFragment& f,
                         const ReferenceMaterial& material, const glm::dvec3& n) {
    glm::dvec4 t4(0.0);
    for (size_t i = 0; i < 3; ++i) {
        const float* t = &s.world_tangents[4 * size_t(f.vertex[i])];
        t4 += f.b[int(i)] * glm::dvec4(t[0], t[1], t[2], t[3]);
    }
    glm::dvec3 t = glm::dvec3(t4) - n * glm::dot(n, glm::dvec3(t4));
    const double tl = glm::length(t);
    if (!(tl > 1e-20) || !std::isfinite(tl)) return n;
    t /= tl;
    const glm::dvec3 b = glm::cross(n, t) * (t4.w < 0.0 ? -1.0 : 1.0);
    const glm::dvec4 texel = sample_slot(s, f, material.normal_texture, 3);
    const glm::dvec3 m((2.0 * texel.x - 1.0) * material.normal_scale,
                       (2.0 * texel.y - 1.0) * material.normal_scale, 2.0 * texel.z - 1.0);
    const glm::dvec3 p = t * m.x + b * m.y + n * m.z;
    const double pl = glm::length(p);
    return pl > 1e-20 && std::isfinite(pl) ? p / pl : n;
}

}  // namespace

double reference_specular(double roughness) {
    return 0.04 * (1.0 - std::clamp(roughness, 0.0, 1.0));
}

double reference_shininess(double roughness) {
    double r = std::clamp(roughness, 0.0, 1.0);
    return std::clamp(2.0 / std::max(r * r * r * r, 1e-8) - 2.0, 1.0, 10000.0);
}

ReferenceMaterial reference_material(const Material& m) {
    ReferenceMaterial r;
    r.base_color = glm::dvec4(m.base_color);
    r.emissive = glm::dvec3(m.emissive);
    r.roughness = m.roughness;
    r.specular = reference_specular(m.roughness);
    r.shininess = reference_shininess(m.roughness);
    r.alpha_cutoff = m.alpha_cutoff;
    r.unlit = m.unlit;
    r.normal_scale = m.normal_scale;
    r.occlusion_strength = m.occlusion_strength;
    return r;
}

ReferenceMaterial reference_material(const MaterialRecord& m) {
    ReferenceMaterial r;
    r.base_color = glm::dvec4(m.base_color[0], m.base_color[1], m.base_color[2], m.base_color[3]);
    r.emissive = glm::dvec3(m.emissive[0], m.emissive[1], m.emissive[2]);
    r.specular = m.specular;
    r.shininess = m.shininess;
    r.roughness = m.roughness;
    r.alpha_cutoff = m.alpha_cutoff;
    r.unlit = (m.flags & CLR_MATERIAL_UNLIT) != 0;
    r.normal_scale = m.normal_scale;
    r.occlusion_strength = m.occlusion_strength;
    return r;
}

ReferenceLight reference_light(const LightRecord& l) {
    ReferenceLight r;
    r.type = l.type;
    r.position = glm::dvec3(l.position[0], l.position[1], l.position[2]);
    r.direction = glm::dvec3(l.direction[0], l.direction[1], l.direction[2]);
    r.radiance = glm::dvec3(l.radiance[0], l.radiance[1], l.radiance[2]);
    r.range = l.range;
    r.cos_inner = l.cos_inner;
    r.cos_outer = l.cos_outer;
    r.attenuation = glm::dvec3(l.attenuation[0], l.attenuation[1], l.attenuation[2]);
    return r;
}

ReferenceFragment reference_fragment(const ReferenceShadingState& s, int px, int py,
                                     const std::array<uint32_t, 3>& vertex, uint32_t draw, bool backface) {
    ReferenceFragment f;
    f.vertex = vertex;
    f.draw = draw;
    f.backface = backface;
    // Perspective-correct barycentrics in 2D homogeneous coordinates: vertex i's weight is
    // f_i = (x_ndc, y_ndc, 1) . (r_j x r_k) with r = (x, y, w) in clip space, over their sum; the
    // derivatives per pixel follow analytically, d(f_i / S) = (df_i - b_i dS) / S.
    const double sx = 2.0 / s.width, sy = 2.0 / s.height;
    const glm::dvec3 p((px + 0.5) * sx - 1.0, (py + 0.5) * sy - 1.0, 1.0);
    std::array<glm::dvec3, 3> r;
    for (size_t i = 0; i < 3; ++i) {
        const float* c = &s.vertices.clip[4 * size_t(vertex[i])];
        r[i] = glm::dvec3(c[0], c[1], c[3]);
    }
    const glm::dvec3 k[3] = {glm::cross(r[1], r[2]), glm::cross(r[2], r[0]), glm::cross(r[0], r[1])};
    glm::dvec3 w(glm::dot(p, k[0]), glm::dot(p, k[1]), glm::dot(p, k[2]));
    double sum = w.x + w.y + w.z;
    f.b = w / sum;
    glm::dvec3 dx(k[0].x, k[1].x, k[2].x), dy(k[0].y, k[1].y, k[2].y);
    f.db_dx = (dx - f.b * (dx.x + dx.y + dx.z)) / sum * sx;
    f.db_dy = (dy - f.b * (dy.x + dy.y + dy.z)) / sum * sy;

    // Error bound of the kernel's float b. Each f_i is a dot product of the pixel (itself a few
    // roundings off) with a cross product: |float f_i - f_i| <= 8u F_i, where F_i sums the
    // magnitudes of every product in it. The sum S adds those and 2u sum |f|, and the division
    // one rounding: |db_i| <= (8u F_i + |b_i| (8u sum F + 2u sum |f|)) / |S| + u |b_i|. Twice
    // that, for second-order terms.
    double F[3], total = 0.0, max_b = 0.0, max_F = 0.0;
    for (int i = 0; i < 3; ++i) {
        const glm::dvec3& a = r[size_t((i + 1) % 3)];
        const glm::dvec3& c = r[size_t((i + 2) % 3)];
        glm::dvec3 mag(std::abs(a.y * c.z) + std::abs(a.z * c.y), std::abs(a.z * c.x) + std::abs(a.x * c.z),
                       std::abs(a.x * c.y) + std::abs(a.y * c.x));
        F[i] = std::abs(p.x) * mag.x + std::abs(p.y) * mag.y + mag.z;
        total += F[i];
        max_F = std::max(max_F, F[i]);
        max_b = std::max(max_b, std::abs(f.b[i]));
    }
    double fsum = std::abs(w.x) + std::abs(w.y) + std::abs(w.z);
    f.b_error = 2.0 * ((8.0 * kFloatRoundoff * max_F +
                        max_b * (8.0 * kFloatRoundoff * total + 2.0 * kFloatRoundoff * fsum)) /
                           std::abs(sum) +
                       kFloatRoundoff * max_b);
    return f;
}

glm::dvec4 reference_base_color(const ReferenceShadingState& s, const ReferenceFragment& f,
                                glm::dvec2 uv_offset, double lod_offset) {
    const DrawRecord& draw = s.draws[f.draw];
    const ReferenceMaterial& material = s.materials[draw.material];
    glm::dvec4 base = material.base_color;
    if (material.base_color_texture >= 0)
        base *= sample_slot(s, f, material.base_color_texture, 0, uv_offset, lod_offset);
    if (s.use_vertex_colors) {
        glm::dvec4 vc(0.0);
        for (size_t i = 0; i < 3; ++i) {
            size_t src = size_t(f.vertex[i]) - draw.dst_vertex_offset + draw.src_vertex_offset;
            vc += f.b[int(i)] * glm::dvec4(s.colors[4 * src], s.colors[4 * src + 1], s.colors[4 * src + 2],
                                           s.colors[4 * src + 3]);
        }
        base *= vc;
    }
    return base;
}

AlphaTest reference_alpha_test(const ReferenceShadingState& s, const ReferenceFragment& f) {
    const DrawRecord& draw = s.draws[f.draw];
    const ReferenceMaterial& material = s.materials[draw.material];
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    double uv_error = 0.0;
    if (material.base_color_texture >= 0) {
        glm::dvec2 uv, d_dx, d_dy;
        fragment_uv(s, f, 0, &uv, &d_dx, &d_dy, &uv_error);
    }
    // The alpha over every corner of the kernel's possible UV error box, at the LOD and 1/64 of
    // a level either side.
    for (double du : {-uv_error, 0.0, uv_error})
        for (double dv : {-uv_error, 0.0, uv_error})
            for (double dl : {-1.0 / 64.0, 0.0, 1.0 / 64.0}) {
                double a = reference_base_color(s, f, glm::dvec2(du, dv), dl).w;
                lo = std::min(lo, a);
                hi = std::max(hi, a);
                if (material.base_color_texture < 0) break;
            }
    // Plus the float products and the interpolated vertex-colour alpha (b_error per vertex).
    double slack = 4.0 * kFloatRoundoff * std::abs(hi) + (s.use_vertex_colors ? 3.0 * f.b_error : 0.0);
    if (lo - slack >= material.alpha_cutoff) return AlphaTest::Keep;
    if (hi + slack < material.alpha_cutoff) return AlphaTest::Discard;
    return AlphaTest::Uncertain;
}

glm::dvec3 reference_shade(const ReferenceShadingState& s, const ReferenceFragment& f) {
    const ReferenceVertices& verts = s.vertices;
    const DrawRecord& draw = s.draws[f.draw];
    const ReferenceMaterial& material = s.materials[draw.material];
    glm::dvec4 base = reference_base_color(s, f);
    if (s.scene_lighting && material.unlit) return glm::dvec3(base);  // KHR_materials_unlit

    double ks = material.specular;
    glm::dvec3 color;
    // The occlusion map scales the ambient term: ambient (1 + strength (R - 1)).
    double ambient = s.ambient;
    if (s.scene_lighting && material.occlusion_texture >= 0)
        ambient *=
            1.0 + material.occlusion_strength * (sample_slot(s, f, material.occlusion_texture, 4).x - 1.0);
    if (s.shading_mode == CLR_SHADING_PHONG) {
        glm::dvec3 pos(0.0), n(0.0);
        for (size_t i = 0; i < 3; ++i) {
            pos += f.b[int(i)] * load3(verts.world, f.vertex[i]);
            n += f.b[int(i)] * load3(verts.normal, f.vertex[i]);
        }
        double nl = glm::length(n);
        if (!(nl > 1e-20) || !std::isfinite(nl)) {
            // Zero or broken normals: the geometric normal of the front face.
            glm::dvec3 p0 = load3(verts.world, f.vertex[0]);
            n = glm::cross(load3(verts.world, f.vertex[1]) - p0, load3(verts.world, f.vertex[2]) - p0);
            nl = glm::length(n);
            if (draw.flags & CLR_DRAW_MIRRORED) n = -n;
        }
        n = nl > 0.0 ? n / nl : glm::dvec3(0.0, 0.0, 1.0);
        if (s.scene_lighting && material.normal_texture >= 0) n = mapped_normal(s, f, material, n);
        if (f.backface) n = -n;
        double shininess = material.shininess;
        if (s.scene_lighting && material.metallic_roughness_texture >= 0) {
            // roughness = factor x G of the metallicRoughness texture, then the same mapping
            double r = material.roughness * sample_slot(s, f, material.metallic_roughness_texture, 2).y;
            ks = reference_specular(r);
            shininess = reference_shininess(r);
        }
        glm::dvec3 diffuse, specular;
        accumulate_lights(s, n, pos, view_direction(s, pos, n), shininess, &diffuse, &specular);
        color = glm::dvec3(base) * (ambient + diffuse) + ks * specular;
    } else {
        // Per-vertex lighting, (ambient + diffuse, specular) of the vertex normal (back faces: its
        // negation): flat takes the provoking (first) vertex's, Gouraud interpolates.
        auto vertex_light = [&](uint32_t v, glm::dvec3* diffuse, glm::dvec3* specular) {
            glm::dvec3 wn = load3(verts.normal, v), world = load3(verts.world, v);
            double nl = glm::length(wn);
            glm::dvec3 n = nl > 0.0 && std::isfinite(nl) ? wn / nl : glm::dvec3(0.0);
            glm::dvec3 view = view_direction(s, world, n);
            if (f.backface) n = -n;
            accumulate_lights(s, n, world, view, material.shininess, diffuse, specular);
            *diffuse += s.ambient;
        };
        glm::dvec3 diffuse(0.0), specular(0.0);
        if (s.shading_mode == CLR_SHADING_FLAT) {
            vertex_light(f.vertex[0], &diffuse, &specular);
        } else {
            for (size_t i = 0; i < 3; ++i) {
                glm::dvec3 d, sp;
                vertex_light(f.vertex[i], &d, &sp);
                diffuse += f.b[int(i)] * d;
                specular += f.b[int(i)] * sp;
            }
        }
        color = glm::dvec3(base) * (diffuse + (ambient - s.ambient)) + ks * specular;
    }
    if (s.use_emissive && s.scene_lighting) {
        glm::dvec3 emissive = material.emissive;
        if (material.emissive_texture >= 0)
            emissive *= glm::dvec3(sample_slot(s, f, material.emissive_texture, 1));
        color += emissive;
    }
    return glm::dvec3(clamp_linear(color.x), clamp_linear(color.y), clamp_linear(color.z));
}

glm::dvec3 reference_shade_pixel(const ReferenceShadingState& s, int px, int py,
                                 const std::array<uint32_t, 3>& vertex, uint32_t draw, bool backface) {
    return reference_shade(s, reference_fragment(s, px, py, vertex, draw, backface));
}

}  // namespace clr
