// Command-line options of the vkpose subcommands: "--name value" pairs and "--flag"s. Unknown
// options, repeated options, missing values and missing required options are one-line errors;
// numbers parse strictly (core/numbers.h) and integers are range-checked.
#pragma once
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace vkpose {

class Options {
 public:
  // `flags` take no value; every other "--x" takes one. Only the `repeatable` options may be
  // given more than once (list() has them in order; get() and required() the first).
  Options(const std::vector<std::string>& args, const std::set<std::string>& known_values,
          const std::set<std::string>& known_flags = {}, const std::set<std::string>& repeatable = {});
  const std::string& required(const std::string& name) const;
  std::string get(const std::string& name, const std::string& fallback = "") const;
  double number(const std::string& name, double fallback) const;  // finite decimal
  int64_t integer(const std::string& name, int64_t fallback, int64_t min, int64_t max) const;
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::vector<std::string> list(const std::string& name) const;
  bool flag(const std::string& name) const { return flags_.count(name) > 0; }
  // Throws when the file an output option names is the file of one of the input options.
  void require_distinct(const std::string& output, const std::vector<std::string>& inputs) const;

 private:
  std::map<std::string, std::string> values_;
  std::map<std::string, std::vector<std::string>> lists_;  // every value of a repeatable option
  std::set<std::string> flags_;
};

}  // namespace vkpose
