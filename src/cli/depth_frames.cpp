#include "src/cli/depth_frames.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "core/numbers.h"

namespace vkpose {

std::vector<std::string> image_files(const Options& o, const std::string& option) {
  std::vector<std::string> out;
  for (const std::string& d : o.list(option)) {
    std::error_code ec;
    if (!std::filesystem::is_directory(d, ec)) {
      out.push_back(d);  // the reader names a missing or non-regular file
      continue;
    }
    std::vector<std::string> pngs;
    for (const auto& e : std::filesystem::directory_iterator(d, ec))
      if (e.is_regular_file(ec) && e.path().extension() == ".png") pngs.push_back(e.path().string());
    if (ec) throw std::runtime_error(option + " " + d + ": cannot list the directory (" + ec.message() + ")");
    if (pngs.empty()) throw std::runtime_error(option + " " + d + ": the directory holds no .png file");
    std::sort(pngs.begin(), pngs.end());
    out.insert(out.end(), pngs.begin(), pngs.end());
  }
  return out;
}

void check_color_option(const ModelSummary& model, bool color_given) {
  if (model.color_input && !color_given)
    throw std::runtime_error(model.path + ": the model sees the colour image (image_modality rgb): give it with --color C.png");
  if (!model.color_input && color_given)
    throw std::runtime_error(model.path + ": the model sees the normal-angle image made from depth; --color is not used by it");
}

EstimatorSettings estimator_settings(const Options& o, bool profile) {
  EstimatorSettings s;
  s.seed = uint32_t(o.integer("--seed", 0, 0, UINT32_MAX));
  s.device = o.get("--device");
  s.precision = parse_precision(o.get("--precision", "auto"), "--precision");
  s.profile = profile;
  const std::string fit = o.get("--fit", "auto");
  if (fit != "auto" && fit != "resize" && fit != "crop")
    throw std::runtime_error("--fit '" + fit + "': expected auto, resize or crop");
  s.fit = fit == "crop" ? CameraFit::Crop : fit == "resize" ? CameraFit::Resize : CameraFit::Auto;
  const std::string refine = o.get("--refine", "icp");
  if (refine != "icp" && refine != "none") throw std::runtime_error("--refine '" + refine + "': expected icp or none");
  s.refine = refine == "icp";
  s.max_windows = int(o.integer("--windows", 4, 1, 64));
  s.yaw_hypotheses = int(o.integer("--hypotheses", 12, 1, 360));
  if (o.has("--tuning") && o.flag("--no-tuning")) throw std::runtime_error("--tuning FILE and --no-tuning exclude each other");
  s.tuning_file = o.get("--tuning");
  s.use_tuning = !o.flag("--no-tuning");
  if (o.has("--crop")) {  // X,Y: the crop window's top-left pixel
    if (s.fit != CameraFit::Crop) throw std::runtime_error("--crop X,Y needs --fit crop");
    const std::string v = o.get("--crop");
    const size_t comma = v.find(',');
    int64_t x, y;
    if (comma == std::string::npos || !parse_integer(v.substr(0, comma), 0, 100000, &x) ||
        !parse_integer(v.substr(comma + 1), 0, 100000, &y))
      throw std::runtime_error("--crop '" + v + "': expected X,Y (pixels, integers in [0, 100000])");
    s.crop_x = int(x), s.crop_y = int(y);
  }
  return s;
}

ProgressBar::ProgressBar(size_t total) : total_(total), active_(total > 1 && isatty(STDERR_FILENO)) {}

ProgressBar::~ProgressBar() {
  if (active_) std::fputc('\n', stderr);
}

void ProgressBar::step() {
  ++done_;
  if (!active_) return;
  const int width = 30, filled = int(width * done_ / total_);
  std::fprintf(stderr, "\r[%s%s] %zu/%zu", std::string(size_t(filled), '#').c_str(),
               std::string(size_t(width - filled), '.').c_str(), done_, total_);
  std::fflush(stderr);
}

}  // namespace vkpose
