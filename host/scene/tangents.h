// tangents.h: tangent frames for normal maps. Where a primitive has a normal map but no TANGENT,
// the glTF specification asks for tangents computed with MikkTSpace's algorithm from the
// positions, normals and the normal map's UVs; tangents.cpp implements that algorithm (from its
// published description) and splits vertices whose corners end up with different tangents.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "scene/scene.h"

namespace clr {

// MikkTSpace's tangent of every corner of a triangle list (indices: 3 per triangle): xyz unit
// and perpendicular to the corner's normal, w = +1 or -1 the handedness, so that the bitangent is
// cross(normal, xyz) * w and points up the texture image (glTF's convention: +Y of a normal map is
// up). Corners of triangles without a usable UV mapping take a tangent of another triangle at the
// same vertex, else any unit vector perpendicular to the normal with w = +1.
std::vector<glm::vec4> mikktspace_corner_tangents(const std::vector<glm::vec3>& positions,
                                                  const std::vector<glm::vec3>& normals,
                                                  const std::vector<glm::vec2>& uvs,
                                                  const std::vector<uint32_t>& indices);

// Fills mesh.tangents from mesh.normal_texcoords (a triangle mesh): a vertex whose corners got
// different tangents is split into one vertex per tangent, every other attribute copied.
void generate_tangents(Mesh& mesh);

// generate_tangents for every triangle mesh whose material has a normal map with UVs and whose
// primitive gave no TANGENT.
void generate_missing_tangents(Scene& scene);

// Rebuilds every per-vertex array of `mesh` so that new vertex i is old vertex source[i]
// (indices are left to the caller).
void remap_vertices(Mesh& mesh, const std::vector<uint32_t>& source);

}  // namespace clr
