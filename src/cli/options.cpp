#include "src/cli/options.h"

#include <filesystem>
#include <stdexcept>

#include "core/numbers.h"

namespace vkpose {

Options::Options(const std::vector<std::string>& args, const std::set<std::string>& known_values,
                 const std::set<std::string>& known_flags, const std::set<std::string>& repeatable) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (known_flags.count(a)) {
      if (!flags_.insert(a).second) throw std::runtime_error("option " + a + " is given twice");
    } else if (known_values.count(a)) {
      if (i + 1 >= args.size()) throw std::runtime_error("option " + a + " needs a value");
      const std::string& v = args[++i];
      if (!values_.emplace(a, v).second && !repeatable.count(a)) throw std::runtime_error("option " + a + " is given twice");
      lists_[a].push_back(v);
    } else {
      throw std::runtime_error("unknown option '" + a + "'");
    }
  }
}

const std::string& Options::required(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw std::runtime_error("missing required option " + name);
  return it->second;
}

std::string Options::get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::vector<std::string> Options::list(const std::string& name) const {
  auto it = lists_.find(name);
  return it == lists_.end() ? std::vector<std::string>{} : it->second;
}

double Options::number(const std::string& name, double fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  double v;
  if (!parse_decimal(it->second, &v))
    throw std::runtime_error("option " + name + " expects a finite decimal number, got '" + it->second + "'");
  return v;
}

int64_t Options::integer(const std::string& name, int64_t fallback, int64_t min, int64_t max) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  int64_t v;
  if (!parse_integer(it->second, min, max, &v))
    throw std::runtime_error("option " + name + " expects an integer in [" + std::to_string(min) + ", " + std::to_string(max) +
                "], got '" + it->second + "'");
  return v;
}

void Options::require_distinct(const std::string& output, const std::vector<std::string>& inputs) const {
  auto out = values_.find(output);
  if (out == values_.end()) return;
  std::error_code ec;
  for (const std::string& in : inputs) {
    auto it = values_.find(in);
    if (it == values_.end()) continue;
    // The same file (hard links included) or, while the output does not exist yet, the same path.
    const bool same = std::filesystem::exists(out->second, ec)
                          ? std::filesystem::equivalent(out->second, it->second, ec)
                          : std::filesystem::weakly_canonical(out->second, ec) == std::filesystem::weakly_canonical(it->second, ec);
    if (same) throw std::runtime_error(output + " " + out->second + " is the " + in + " input; refusing to overwrite it");
  }
}

}  // namespace vkpose
