#include "engine/spirv_layout.h"

#include <algorithm>
#include <map>
#include <string>

#include "core/error.h"

namespace vkpose {
namespace {

// The SPIR-V opcodes, decorations and storage classes read here (SPIR-V 1.3 specification).
enum : uint32_t {
  kOpDecorate = 71, kOpTypeBool = 20, kOpTypeInt = 21, kOpTypeFloat = 22, kOpTypeVector = 23, kOpTypeMatrix = 24,
  kOpTypeArray = 28, kOpTypeStruct = 30, kOpTypePointer = 32, kOpConstant = 43, kOpConstantComposite = 44,
  kOpSpecConstant = 50, kOpSpecConstantComposite = 51, kOpSpecConstantOp = 52, kOpVariable = 59,
  kOpCompositeExtract = 81, kOpIAdd = 128, kOpIMul = 132,
  kDecorationSpecId = 1, kStorageWorkgroup = 4,
};

struct Type {
  uint64_t size = 0, align = 4;
};

}  // namespace

uint64_t workgroup_memory_bytes(const ShaderModuleData& module, const std::vector<int32_t>& spec) {
  std::map<uint32_t, uint32_t> spec_id;                // result id -> SpecId
  std::map<uint32_t, std::vector<int64_t>> constants;  // result id -> value (several for composites)
  std::map<uint32_t, Type> types;
  std::map<uint32_t, uint32_t> workgroup_pointers;     // pointer type id -> pointee
  uint64_t total = 0;
  const uint32_t* w = module.words;
  for (size_t at = 5; at < module.word_count;) {
    const uint32_t count = w[at] >> 16, op = w[at] & 0xFFFF;
    if (count == 0 || at + count > module.word_count)
      throw Error("shader '" + std::string(module.name) + "': malformed SPIR-V");
    const uint32_t* a = w + at + 1;  // operands
    auto value = [&](uint32_t id) -> int64_t {
      auto it = constants.find(id);
      return it == constants.end() || it->second.empty() ? 0 : it->second[0];
    };
    switch (op) {
      case kOpDecorate:
        if (a[1] == kDecorationSpecId) spec_id[a[0]] = a[2];
        break;
      case kOpTypeBool: types[a[0]] = {4, 4}; break;
      case kOpTypeInt: case kOpTypeFloat: types[a[0]] = {a[1] / 8, a[1] / 8}; break;
      case kOpTypeVector: case kOpTypeMatrix: {
        const Type& c = types[a[1]];
        const uint64_t n = a[2] == 3 ? 4 : a[2];
        types[a[0]] = {c.size * n, c.size * n};
        break;
      }
      case kOpTypeArray: {
        const Type& e = types[a[1]];
        const uint64_t stride = (e.size + e.align - 1) / e.align * e.align;
        types[a[0]] = {stride * uint64_t(value(a[2])), e.align};
        break;
      }
      case kOpTypeStruct: {
        Type s{0, 4};
        for (uint32_t i = 1; i < count - 1; ++i) {
          const Type& m = types[a[i]];
          s.size = (s.size + m.align - 1) / m.align * m.align + m.size;
          s.align = std::max(s.align, m.align);
        }
        types[a[0]] = s;
        break;
      }
      case kOpTypePointer:
        if (a[1] == kStorageWorkgroup) workgroup_pointers[a[0]] = a[2];
        break;
      case kOpConstant: constants[a[1]] = {int64_t(int32_t(a[2]))}; break;
      case kOpSpecConstant: {
        auto id = spec_id.find(a[1]);
        const bool set = id != spec_id.end() && id->second < spec.size();
        constants[a[1]] = {set ? int64_t(spec[id->second]) : int64_t(int32_t(a[2]))};
        break;
      }
      case kOpConstantComposite: case kOpSpecConstantComposite: {
        std::vector<int64_t> parts;
        for (uint32_t i = 2; i < count - 1; ++i) parts.push_back(value(a[i]));
        constants[a[1]] = parts;
        break;
      }
      case kOpSpecConstantOp: {
        const uint32_t inner = a[2];
        int64_t v = 0;
        if (inner == kOpCompositeExtract) {
          const auto& parts = constants[a[3]];
          v = a[4] < parts.size() ? parts[a[4]] : 0;
        } else if (inner == kOpIAdd) {
          v = value(a[3]) + value(a[4]);
        } else if (inner == kOpIMul) {
          v = value(a[3]) * value(a[4]);
        }
        constants[a[1]] = {v};
        break;
      }
      case kOpVariable:
        if (a[2] == kStorageWorkgroup) total += types[workgroup_pointers[a[0]]].size;
        break;
      default: break;
    }
    at += count;
  }
  return total;
}

}  // namespace vkpose
