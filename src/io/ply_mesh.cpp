#include "src/io/ply_mesh.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/input_file.h"

namespace vkpose {
namespace {

enum class PlyType { I8, U8, I16, U16, I32, U32, F32, F64 };

PlyType parse_type(const std::string& s, const std::string& path) {
  if (s == "char" || s == "int8") return PlyType::I8;
  if (s == "uchar" || s == "uint8") return PlyType::U8;
  if (s == "short" || s == "int16") return PlyType::I16;
  if (s == "ushort" || s == "uint16") return PlyType::U16;
  if (s == "int" || s == "int32") return PlyType::I32;
  if (s == "uint" || s == "uint32") return PlyType::U32;
  if (s == "float" || s == "float32") return PlyType::F32;
  if (s == "double" || s == "float64") return PlyType::F64;
  throw InputError(path + ": unknown PLY property type '" + s + "'");
}

size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::I8: case PlyType::U8: return 1;
    case PlyType::I16: case PlyType::U16: return 2;
    case PlyType::I32: case PlyType::U32: case PlyType::F32: return 4;
    case PlyType::F64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  PlyType type = PlyType::F32;
  bool is_list = false;
  PlyType count_type = PlyType::U8;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> props;
};

// Reads one value of type t, ascii or binary little-endian, as double.
class ValueReader {
 public:
  ValueReader(std::istream& in, bool binary, const std::string& path) : in_(in), binary_(binary), path_(path) {}
  double read(PlyType t) {
    if (!binary_) {
      double v;
      if (!(in_ >> v)) throw InputError(path_ + ": truncated or malformed PLY data");
      return v;
    }
    unsigned char b[8];
    if (!in_.read(reinterpret_cast<char*>(b), std::streamsize(type_size(t))))
      throw InputError(path_ + ": truncated PLY data");
    switch (t) {
      case PlyType::I8: return double(int8_t(b[0]));
      case PlyType::U8: return double(b[0]);
      case PlyType::I16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::U16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::I32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::U32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case PlyType::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0;
  }

 private:
  std::istream& in_;
  bool binary_;
  const std::string& path_;
};

}  // namespace

Mesh read_ply(const std::string& path) {
  require_regular_file(path, "PLY file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open PLY file");
  std::string line;
  std::getline(in, line);
  if (line.rfind("ply", 0) != 0) throw InputError(path + ": not a PLY file (no 'ply' magic)");
  bool binary = false;
  std::vector<Element> elements;
  while (true) {
    if (!std::getline(in, line)) throw InputError(path + ": PLY header has no end_header");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "end_header") break;
    if (kw == "format") {
      std::string fmt;
      ls >> fmt;
      if (fmt == "binary_little_endian") binary = true;
      else if (fmt != "ascii") throw InputError(path + ": unsupported PLY format '" + fmt + "'");
    } else if (kw == "element") {
      Element e;
      if (!(ls >> e.name >> e.count) || e.count > 100000000)  // also "-1", which wraps to a huge count
        throw InputError(path + ": PLY element '" + e.name + "' has no count of at most 100000000");
      elements.push_back(e);
    } else if (kw == "property") {
      if (elements.empty()) throw InputError(path + ": PLY property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, vt;
        ls >> ct >> vt >> p.name;
        p.is_list = true;
        p.count_type = parse_type(ct, path);
        p.type = parse_type(vt, path);
      } else {
        p.type = parse_type(t, path);
        ls >> p.name;
      }
      elements.back().props.push_back(p);
    }
  }

  Mesh mesh;
  ValueReader reader(in, binary, path);
  for (const Element& e : elements) {
    int ix = -1, iy = -1, iz = -1, iface = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const std::string& n = e.props[k].name;
      if (n == "x") ix = int(k);
      if (n == "y") iy = int(k);
      if (n == "z") iz = int(k);
      if (e.props[k].is_list && (n == "vertex_indices" || n == "vertex_index")) iface = int(k);
    }
    if (e.name == "vertex" && (ix < 0 || iy < 0 || iz < 0)) throw InputError(path + ": PLY vertices lack x, y or z");
    std::vector<double> values(e.props.size());
    std::vector<int> poly;
    for (size_t i = 0; i < e.count; ++i) {
      for (size_t k = 0; k < e.props.size(); ++k) {
        const Property& p = e.props[k];
        if (!p.is_list) {
          values[k] = reader.read(p.type);
          continue;
        }
        const double n = reader.read(p.count_type);
        if (!(n >= 0 && n <= 1e6)) throw InputError(path + ": PLY list of bad length in element '" + e.name + "'");
        const bool faces = int(k) == iface && e.name == "face";
        poly.resize(size_t(n));
        for (int& v : poly) {
          const double value = reader.read(p.type);  // any numeric type: a face index is checked before the cast
          if (!faces) continue;
          if (!(value >= 0 && value <= INT32_MAX) || value != std::floor(value))
            throw InputError(path + ": PLY face index " + std::to_string(value) + " is not a vertex index");
          v = int(value);
        }
        if (!faces) continue;
        for (size_t j = 2; j < poly.size(); ++j) mesh.triangles.push_back({poly[0], poly[j - 1], poly[j]});
      }
      if (e.name == "vertex") mesh.vertices.emplace_back(values[ix], values[iy], values[iz]);
    }
  }
  if (mesh.vertices.empty()) throw InputError(path + ": PLY file has no vertices");
  for (const auto& t : mesh.triangles)
    for (int v : t)
      if (v < 0 || v >= int(mesh.vertices.size()))
        throw InputError(path + ": PLY face index " + std::to_string(v) + " out of range (" +
                    std::to_string(mesh.vertices.size()) + " vertices)");
  return mesh;
}

}  // namespace vkpose
