// scene.cpp: Scene queries shared by the loader, the camera and the renderer.
#include "scene/scene.h"

#include <cmath>
#include <limits>

#include "scene/posed_geometry.h"

namespace clr {

namespace {

const Mesh* drawn_mesh(const Scene& scene, const Draw& draw) {
    if (draw.mesh < 0 || static_cast<size_t>(draw.mesh) >= scene.meshes.size()) return nullptr;
    return &scene.meshes[static_cast<size_t>(draw.mesh)];
}

// Vertex ids a mesh's primitives reference, each once, ascending.
std::vector<uint32_t> referenced_vertices(const Mesh& mesh) {
    std::vector<char> used(mesh.positions.size(), 0);
    for (uint32_t index : mesh.indices) {
        if (index < used.size()) used[index] = 1;
    }
    std::vector<uint32_t> vertices;
    for (size_t v = 0; v < used.size(); ++v) {
        if (used[v]) vertices.push_back(static_cast<uint32_t>(v));
    }
    return vertices;
}

uint64_t primitives_of(const Scene& scene, Topology topology) {
    const size_t per_primitive = topology == Topology::Triangles ? 3 : topology == Topology::Lines ? 2 : 1;
    uint64_t count = 0;
    for (const Draw& draw : scene.draws) {
        const Mesh* mesh = drawn_mesh(scene, draw);
        if (mesh && mesh->topology == topology) count += mesh->indices.size() / per_primitive;
    }
    return count;
}

}  // namespace

uint64_t Scene::triangle_count() const {
    return primitives_of(*this, Topology::Triangles);
}

uint64_t Scene::line_count() const {
    return primitives_of(*this, Topology::Lines);
}

uint64_t Scene::point_count() const {
    return primitives_of(*this, Topology::Points);
}

uint64_t Scene::vertex_count() const {
    uint64_t count = 0;
    for (const Draw& draw : draws) {
        if (const Mesh* mesh = drawn_mesh(*this, draw)) count += mesh->positions.size();
    }
    return count;
}

bool Scene::has_texcoords() const {
    for (const Draw& draw : draws) {
        const Mesh* mesh = drawn_mesh(*this, draw);
        if (mesh && !mesh->texcoords.empty()) return true;
    }
    return false;
}

bool Scene::has_colors() const {
    for (const Draw& draw : draws) {
        const Mesh* mesh = drawn_mesh(*this, draw);
        if (mesh && !mesh->colors.empty()) return true;
    }
    return false;
}

bool Scene::bounds(glm::vec3& lo, glm::vec3& hi) const {
    const float inf = std::numeric_limits<float>::infinity();
    glm::vec3 box_lo(inf), box_hi(-inf);
    bool any = false;
    // A mesh instanced by many nodes is scanned for its referenced vertices once.
    std::vector<std::vector<uint32_t>> referenced(meshes.size());
    std::vector<char> scanned(meshes.size(), 0);
    for (const Draw& draw : draws) {
        const Mesh* mesh = drawn_mesh(*this, draw);
        if (!mesh) continue;
        const size_t m = static_cast<size_t>(draw.mesh);
        if (!scanned[m]) {
            referenced[m] = referenced_vertices(*mesh);
            scanned[m] = 1;
        }
        for (uint32_t v : referenced[m]) {
            // Posed as the vertex stage poses it (morph targets, skin), so a camera fitted to
            // these bounds frames what is drawn.
            const glm::vec3 p = posed_position(*mesh, draw, v);
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
            box_lo = glm::min(box_lo, p);
            box_hi = glm::max(box_hi, p);
            any = true;
        }
    }
    if (any) {
        lo = box_lo;
        hi = box_hi;
    }
    return any;
}

}  // namespace clr
