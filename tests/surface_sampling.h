// Test helper: an object's SurfaceModel sampled from its mesh, as convert.py --mesh makes the
// product's (points uniformly by triangle area, each with its face's unit normal).
#pragma once
#include <cstdint>

#include "src/io/ply_mesh.h"
#include "src/scene/surface_model.h"

namespace vkpose {

// The mesh with every vertex multiplied by `factor` (BOP millimetres -> metres: 1e-3).
Mesh scaled_mesh(const Mesh& mesh, double factor);
double mesh_area(const Mesh& mesh);
// `count` points, seeded; normals follow the triangles' winding (counter-clockwise = outward in BOP).
SurfaceModel sample_surface(const Mesh& mesh, int count, uint32_t seed);

}  // namespace vkpose
