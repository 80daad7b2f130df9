// The frames of `vkpose estimate` / `bench`: the --depth and --color options (files, or directories whose
// *.png files are taken in name order), the shared options that build an Estimator, and a
// progress bar on stderr when it is a terminal.
#pragma once
#include <string>
#include <vector>

#include <vkpose/vkpose.h>

#include "src/cli/options.h"

namespace vkpose {

// Every value of `option` (--depth, --color) in order; a directory contributes its regular *.png
// files sorted by name. Throws when a directory holds no PNG; none given: an empty list.
std::vector<std::string> image_files(const Options& o, const std::string& option);

// Throws unless --color was given exactly for a colour model (image_modality rgb).
void check_color_option(const ModelSummary& model, bool color_given);

// --seed, --device, --precision, --fit resize|crop, --crop X,Y (and `profile`).
EstimatorSettings estimator_settings(const Options& o, bool profile);

// "[#####.....] k/n" on stderr, redrawn in place; silent unless stderr is a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(size_t total);
  ~ProgressBar();  // ends the line
  void step();

 private:
  size_t total_, done_ = 0;
  bool active_;
};

}  // namespace vkpose
