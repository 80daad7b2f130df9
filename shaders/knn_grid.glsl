// The uniform grid a KNN searches (built by knn_grid_setup/count/scatter.comp, searched by
// knn.comp): cubic cells of side s from the support points' bounding-box corner `lo`, at most
// 1024 per axis, cell id x + dims.x·(y + dims.y·z). `margin` (metres) widens every cell box
// when the search bounds distances, covering the rounding of the cell assignment.
struct KnnGrid {
  vec4 lo_s;        // lo.xyz, s
  vec4 inv_margin;  // 1/s, margin
  ivec4 dims;       // cells along x, y, z; total
};

// The cell holding p, clamped to the grid (points beyond the box land in its border cells).
ivec3 knn_cell(vec3 p, KnnGrid g) {
  const vec3 t = clamp((p - g.lo_s.xyz) * g.inv_margin.x, vec3(-1), vec3(g.dims.xyz));
  return clamp(ivec3(floor(t)), ivec3(0), g.dims.xyz - 1);
}

int knn_cell_id(ivec3 c, KnnGrid g) { return c.x + g.dims.x * (c.y + g.dims.y * c.z); }
