// Triangle meshes from PLY files (ascii and binary_little_endian; vertex x, y, z of any numeric
// type; faces as a list property, polygons fan-triangulated). Units are whatever the file holds
// (BOP models: mm).
#pragma once
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace vkpose {

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;  // vertex indices
};

// Throws an Error naming the file and what is wrong (unknown format, missing x/y/z, truncated
// data, a face index out of range).
Mesh read_ply(const std::string& path);

}  // namespace vkpose
