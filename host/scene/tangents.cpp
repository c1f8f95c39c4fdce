// tangents.cpp: MikkTSpace's tangent generation (see tangents.h), from the algorithm's
// description:
//  1. Corners whose vertices have the same position, normal and UV are one vertex.
//  2. Each triangle has a tangent dP/du (direction only) from its positions and UVs, and an
//     orientation: the sign of its UV area. A triangle with zero UV area or degenerate positions
//     has no tangent of its own.
//  3. At each vertex, the triangles around it form groups: two triangles join when they share an
//     edge through that vertex (with consistent winding) and have the same orientation. A group
//     is one tangent space; mirrored UVs (opposite orientations) never share one.
//  4. A group's tangent is the sum, over its corners, of the triangle tangent projected into the
//     plane of the vertex normal and normalised, weighted by the corner's angle; normalised. Its
//     handedness is the orientation. (MikkTSpace's default angular threshold is 180 degrees, so
//     it never splits a group further.)
// MikkTSpace reads texture space with v pointing up the image; glTF's v points down, so v is
// negated here: the tangent is unchanged and the handedness follows glTF's convention.
#include "scene/tangents.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numeric>
#include <unordered_map>

namespace clr {

namespace {

uint32_t float_key(float f) {
    if (f == 0.0f) f = 0.0f;  // -0 and +0 are the same value
    uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    return bits;
}

struct VertexKey {
    std::array<uint32_t, 8> words;
    bool operator==(const VertexKey& o) const { return words == o.words; }
};
struct VertexKeyHash {
    size_t operator()(const VertexKey& k) const {
        uint64_t h = 1469598103934665603ull;
        for (uint32_t w : k.words) h = (h ^ w) * 1099511628211ull;
        return size_t(h);
    }
};

// One id per distinct (position, normal, UV) of the corners' vertices.
std::vector<uint32_t> weld_corners(const std::vector<glm::vec3>& positions,
                                   const std::vector<glm::vec3>& normals, const std::vector<glm::vec2>& uvs,
                                   const std::vector<uint32_t>& indices) {
    std::unordered_map<VertexKey, uint32_t, VertexKeyHash> ids;
    std::vector<uint32_t> vertex_id(positions.size(), UINT32_MAX);
    std::vector<uint32_t> welded(indices.size());
    for (size_t c = 0; c < indices.size(); ++c) {
        const uint32_t v = indices[c];
        if (vertex_id[v] == UINT32_MAX) {
            const glm::vec3 p = positions[v], n = normals[v];
            const glm::vec2 t = uvs[v];
            VertexKey key{{float_key(p.x), float_key(p.y), float_key(p.z), float_key(n.x), float_key(n.y),
                           float_key(n.z), float_key(t.x), float_key(t.y)}};
            vertex_id[v] = ids.emplace(key, uint32_t(ids.size())).first->second;
        }
        welded[c] = vertex_id[v];
    }
    return welded;
}

struct DisjointSets {
    std::vector<uint32_t> parent;
    explicit DisjointSets(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    uint32_t find(uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void join(uint32_t a, uint32_t b) {
        a = find(a);
        b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
};

// Any unit vector perpendicular to n.
glm::dvec3 perpendicular(const glm::dvec3& n) {
    const glm::dvec3 axis = std::abs(n.x) < 0.9 ? glm::dvec3(1.0, 0.0, 0.0) : glm::dvec3(0.0, 1.0, 0.0);
    glm::dvec3 t = axis - n * glm::dot(n, axis);
    const double l = glm::length(t);
    return l > 0.0 ? t / l : glm::dvec3(1.0, 0.0, 0.0);
}

glm::dvec3 unit_normal(const glm::vec3& n) {
    const glm::dvec3 d(n);
    const double l = glm::length(d);
    return l > 0.0 && std::isfinite(l) ? d / l : glm::dvec3(0.0, 0.0, 1.0);
}

}  // namespace

std::vector<glm::vec4> mikktspace_corner_tangents(const std::vector<glm::vec3>& positions,
                                                  const std::vector<glm::vec3>& normals,
                                                  const std::vector<glm::vec2>& uvs,
                                                  const std::vector<uint32_t>& indices) {
    const size_t corners = indices.size() / 3 * 3, triangles = corners / 3;
    const std::vector<uint32_t> welded = weld_corners(positions, normals, uvs, indices);

    // Per triangle: its tangent direction, orientation, and whether it has a tangent at all.
    std::vector<glm::dvec3> face_tangent(triangles);
    std::vector<char> preserving(triangles), has_tangent(triangles);
    for (size_t t = 0; t < triangles; ++t) {
        const glm::dvec3 p0(positions[indices[3 * t]]), p1(positions[indices[3 * t + 1]]),
            p2(positions[indices[3 * t + 2]]);
        // v negated: MikkTSpace's texture space (see the file comment).
        auto uv = [&](size_t k) {
            const glm::vec2 u = uvs[indices[3 * t + k]];
            return glm::dvec2(u.x, -double(u.y));
        };
        const glm::dvec3 d1 = p1 - p0, d2 = p2 - p0;
        const glm::dvec2 t21 = uv(1) - uv(0), t31 = uv(2) - uv(0);
        const double area = t21.x * t31.y - t21.y * t31.x;
        const glm::dvec3 os = t31.y * d1 - t21.y * d2;  // dP/du times the UV area
        const double os_length = glm::length(os);
        const bool flat_positions = glm::length(glm::cross(d1, d2)) == 0.0;
        preserving[t] = area > 0.0;
        has_tangent[t] = area != 0.0 && os_length > 0.0 && std::isfinite(os_length) && !flat_positions &&
                         welded[3 * t] != welded[3 * t + 1] && welded[3 * t] != welded[3 * t + 2] &&
                         welded[3 * t + 1] != welded[3 * t + 2];
        face_tangent[t] = has_tangent[t] ? os * ((area > 0.0 ? 1.0 : -1.0) / os_length) : glm::dvec3(0.0);
    }

    // Groups: corners at the same vertex of neighbouring triangles of the same orientation.
    DisjointSets groups(corners);
    std::unordered_map<uint64_t, std::vector<uint32_t>> edges;  // (welded a, welded b) -> triangles
    auto edge_key = [](uint32_t a, uint32_t b) { return uint64_t(a) << 32 | b; };
    for (size_t t = 0; t < triangles; ++t)
        if (has_tangent[t])
            for (int k = 0; k < 3; ++k)
                edges[edge_key(welded[3 * t + k], welded[3 * t + (k + 1) % 3])].push_back(uint32_t(t));
    auto corner_at = [&](uint32_t t, uint32_t vertex) {
        for (uint32_t k = 0; k < 3; ++k)
            if (welded[3 * t + k] == vertex) return 3 * t + k;
        return UINT32_MAX;
    };
    for (size_t t = 0; t < triangles; ++t) {
        if (!has_tangent[t]) continue;
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = welded[3 * t + k], b = welded[3 * t + (k + 1) % 3];
            const auto across = edges.find(edge_key(b, a));  // the neighbour winds the edge the other way
            if (across == edges.end()) continue;
            for (uint32_t u : across->second) {
                if (u == t || preserving[u] != preserving[t]) continue;
                groups.join(uint32_t(3 * t + k), corner_at(u, a));
                groups.join(uint32_t(3 * t + (k + 1) % 3), corner_at(u, b));
            }
        }
    }

    // Each group's angle-weighted sum of the projected triangle tangents.
    std::vector<glm::dvec3> sum(corners, glm::dvec3(0.0));
    for (size_t c = 0; c < corners; ++c) {
        const size_t t = c / 3;
        if (!has_tangent[t]) continue;
        const glm::dvec3 n = unit_normal(normals[indices[c]]);
        const glm::dvec3 p(positions[indices[c]]), next(positions[indices[3 * t + (c + 1) % 3]]),
            prev(positions[indices[3 * t + (c + 2) % 3]]);
        auto in_plane = [&](glm::dvec3 v) {
            v -= n * glm::dot(n, v);
            const double l = glm::length(v);
            return l > 0.0 ? v / l : glm::dvec3(0.0);
        };
        const glm::dvec3 e1 = in_plane(next - p), e2 = in_plane(prev - p);
        const double angle = std::acos(std::clamp(glm::dot(e1, e2), -1.0, 1.0));
        sum[groups.find(uint32_t(c))] += angle * in_plane(face_tangent[t]);
    }

    // Corner results; corners without a tangent of their own borrow one at the same vertex.
    std::vector<glm::vec4> out(indices.size(), glm::vec4(1.0f, 0.0f, 0.0f, 1.0f));
    std::vector<uint32_t> donor(welded.empty() ? 0 : *std::max_element(welded.begin(), welded.end()) + 1,
                                UINT32_MAX);
    std::vector<char> resolved(corners, 0);
    for (size_t c = 0; c < corners; ++c) {
        const glm::dvec3 n = unit_normal(normals[indices[c]]);
        const glm::dvec3 s = sum[groups.find(uint32_t(c))];
        const glm::dvec3 projected = s - n * glm::dot(n, s);
        const double l = glm::length(projected);
        if (!has_tangent[c / 3] || !(l > 0.0) || !std::isfinite(l)) continue;
        const glm::dvec3 tangent = projected / l;
        out[c] = glm::vec4(glm::vec3(tangent), preserving[c / 3] ? 1.0f : -1.0f);
        resolved[c] = 1;
        if (donor[welded[c]] == UINT32_MAX) donor[welded[c]] = uint32_t(c);
    }
    for (size_t c = 0; c < corners; ++c) {
        if (resolved[c]) continue;
        const uint32_t from = donor[welded[c]];
        out[c] = from != UINT32_MAX
                     ? out[from]
                     : glm::vec4(glm::vec3(perpendicular(unit_normal(normals[indices[c]]))), 1.0f);
    }
    return out;
}

void remap_vertices(Mesh& mesh, const std::vector<uint32_t>& source) {
    auto remap = [&](auto& values) {
        if (values.empty()) return;
        std::remove_reference_t<decltype(values)> out(source.size());
        for (size_t i = 0; i < source.size(); ++i) out[i] = values[source[i]];
        values = std::move(out);
    };
    remap(mesh.positions);
    remap(mesh.normals);
    remap(mesh.texcoords);
    remap(mesh.emissive_texcoords);
    remap(mesh.roughness_texcoords);
    remap(mesh.normal_texcoords);
    remap(mesh.occlusion_texcoords);
    remap(mesh.untransformed_texcoords);
    remap(mesh.colors);
    remap(mesh.tangents);
    for (int set = 0; set < 2; ++set) {
        remap(mesh.joints[set]);
        remap(mesh.weights[set]);
    }
    for (MorphTarget& target : mesh.morph_targets) {
        remap(target.positions);
        remap(target.normals);
        remap(target.tangents);
    }
}

void generate_tangents(Mesh& mesh) {
    const std::vector<glm::vec4> corner =
        mikktspace_corner_tangents(mesh.positions, mesh.normals, mesh.normal_texcoords, mesh.indices);
    // A vertex keeps its index for its first tangent; each further distinct tangent gets a copy.
    const size_t vertex_total = mesh.positions.size();
    std::vector<uint32_t> source(vertex_total);
    std::iota(source.begin(), source.end(), 0u);
    std::vector<glm::vec4> tangents(vertex_total, glm::vec4(0.0f));
    std::vector<char> assigned(vertex_total, 0);
    std::vector<std::vector<uint32_t>> copies(vertex_total);  // split vertices of each vertex
    for (size_t c = 0; c < corner.size(); ++c) {
        const uint32_t v = mesh.indices[c];
        if (!assigned[v]) {
            assigned[v] = 1;
            tangents[v] = corner[c];
            continue;
        }
        if (tangents[v] == corner[c]) continue;
        uint32_t index = UINT32_MAX;
        for (uint32_t copy : copies[v])
            if (tangents[copy] == corner[c]) index = copy;
        if (index == UINT32_MAX) {
            index = uint32_t(source.size());
            source.push_back(v);
            tangents.push_back(corner[c]);
            copies[v].push_back(index);
        }
        mesh.indices[c] = index;
    }
    // Vertices no triangle uses still need a valid frame.
    for (size_t v = 0; v < vertex_total; ++v)
        if (!assigned[v])
            tangents[v] = glm::vec4(glm::vec3(perpendicular(unit_normal(mesh.normals[v]))), 1.0f);
    mesh.tangents.clear();
    if (source.size() > vertex_total) remap_vertices(mesh, source);
    mesh.tangents = std::move(tangents);
}

void generate_missing_tangents(Scene& scene) {
    for (Mesh& mesh : scene.meshes) {
        if (mesh.topology != Topology::Triangles || !mesh.tangents.empty() || mesh.normal_texcoords.empty() ||
            mesh.material < 0 || mesh.indices.empty())
            continue;
        if (scene.materials[size_t(mesh.material)].normal_texture < 0) continue;
        generate_tangents(mesh);
    }
}

}  // namespace clr
