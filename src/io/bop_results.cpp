#include "src/io/bop_results.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/input_file.h"
#include "core/numbers.h"

namespace vkpose {
namespace {

std::vector<double> numbers(const std::string& field, size_t n, const std::string& what) {
  std::istringstream s(field);
  std::vector<double> v;
  double x;
  for (std::string item; s >> item; v.push_back(x))
    if (!parse_decimal(item, &x)) throw InputError(what + ": '" + item + "' is not a finite decimal number");
  if (v.size() != n) throw InputError(what + ": expected " + std::to_string(n) + " space-separated numbers in '" + field + "'");
  return v;
}

int integer_field(const std::string& field, const char* name, const std::string& what) {
  int64_t v;
  if (!parse_integer(field, INT32_MIN, INT32_MAX, &v)) throw InputError(what + ": " + name + " '" + field + "' is not an integer");
  return int(v);
}

double number_field(const std::string& field, const char* name, const std::string& what) {
  double v;
  if (!parse_decimal(field, &v)) throw InputError(what + ": " + name + " '" + field + "' is not a finite decimal number");
  return v;
}

}  // namespace

std::vector<BopEstimate> read_bop_results(const std::string& path) {
  require_regular_file(path, "results file");
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open results file");
  std::vector<BopEstimate> out;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1 && line.find("scene_id,im_id,obj_id,score,R,t,time") != std::string::npos) continue;
    if (line.empty()) continue;
    const std::string what = path + ":" + std::to_string(line_no);
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string item; std::getline(ss, item, ',');) f.push_back(item);
    if (line.back() == ',') f.push_back("");  // getline drops a trailing empty field
    if (f.size() != 7) throw InputError(what + ": a line must have 7 comma-separated fields, this has " + std::to_string(f.size()));
    BopEstimate e;
    e.scene_id = integer_field(f[0], "scene_id", what);
    e.im_id = integer_field(f[1], "im_id", what);
    e.obj_id = integer_field(f[2], "obj_id", what);
    e.score = number_field(f[3], "score", what);
    e.time = number_field(f[6], "time", what);
    auto R = numbers(f[4], 9, what + " R");
    auto t = numbers(f[5], 3, what + " t");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) e.R(r, c) = R[r * 3 + c];
    e.t = {t[0], t[1], t[2]};
    out.push_back(e);
  }
  return out;
}

void write_bop_results(const std::string& path, const std::vector<BopEstimate>& estimates) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw InputError(path + ": cannot write results file");
    out.precision(17);
    out << "scene_id,im_id,obj_id,score,R,t,time\n";
    for (const BopEstimate& e : estimates) {
      out << e.scene_id << ',' << e.im_id << ',' << e.obj_id << ',' << e.score << ',';
      for (int i = 0; i < 9; ++i) out << (i ? " " : "") << e.R(i / 3, i % 3);
      out << ',' << e.t(0) << ' ' << e.t(1) << ' ' << e.t(2) << ',' << e.time << '\n';
    }
    out.close();  // flushes: a full disk shows here
    if (!out) {
      std::remove(tmp.c_str());
      throw InputError(path + ": write failed");
    }
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace vkpose
