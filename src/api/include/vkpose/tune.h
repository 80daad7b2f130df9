// Tuning by measurement: times the candidate kernel configurations of each distinct tunable
// shape of a model's network on the selected device (GEMM tiles and read paths, the window
// attention's variants, Winograd or direct 3x3 convolutions) and stores those that beat the
// kernel rules' choice by 10 % in a tuning file, which Estimators on the same device, driver,
// build, device profile and precision then use (EstimatorSettings::tuning_file).
#pragma once
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <vkpose/vkpose.h>

namespace vkpose {

struct TuneSettings {
  std::string device;       // as EstimatorSettings::device
  Precision precision = Precision::Auto;  // the network build whose shapes are tuned
  bool validation = false;
  std::string tuning_file;  // "" = the default file (EstimatorSettings::tuning_file)
  int repetitions = 3;      // timed runs per candidate after a warm-up (the median counts), >= 1
  int max_candidates = 0;   // tiles or variants per shape, the rule's first (0: all); for quick checks
};

struct TunedShapeRow {
  std::string shape;                        // "gemm 19200x96x384 taps 9", "attention 60x80x96 heads 3 window 7"
  std::string default_choice, best_choice;  // the kernel rules' and the fastest
  double default_ms = 0, best_ms = 0;       // median wall time of one run, submit and wait
};

struct TuneReport {
  std::string device, driver, tuning_file;
  std::vector<TunedShapeRow> shapes;
  size_t candidates = 0;  // configurations timed
  double seconds = 0;     // the whole tuning, network build included
  // Candidates that failed to build or run ("<shape>: <choice>: <message>"), counted as
  // infinitely slow; the rule's own choice failing ends the tuning with an error instead.
  std::vector<std::string> failed;
};

// Builds the model's network once to collect its tunable shapes, times their candidates and
// writes the winners into the tuning file (this device's entry replaced, other devices' kept;
// atomically). `progress(done, total)` follows the candidates (may be empty).
TuneReport tune_model(const std::string& model_path, const TuneSettings& settings,
                      const std::function<void(size_t done, size_t total)>& progress = {});

}  // namespace vkpose
