#include "src/cli/options.h"

#include <cstdlib>

#include "engine/error.h"

namespace vkpose {

Options::Options(const std::vector<std::string>& args, const std::set<std::string>& known_values,
                 const std::set<std::string>& known_flags) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (known_flags.count(a)) {
      flags_.insert(a);
    } else if (known_values.count(a)) {
      if (i + 1 >= args.size()) throw Error("option " + a + " needs a value");
      values_[a] = args[++i];
    } else {
      throw Error("unknown option '" + a + "'");
    }
  }
}

const std::string& Options::required(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw Error("missing required option " + name);
  return it->second;
}

std::string Options::get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

double Options::number(const std::string& name, double fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (!end || *end || it->second.empty()) throw Error("option " + name + " expects a number, got '" + it->second + "'");
  return v;
}

}  // namespace vkpose
