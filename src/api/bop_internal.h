// What vkpose::bop's two halves (score, evaluate) share: the dataset options and the accuracy
// table from the internal readers and metrics (not installed).
#pragma once
#include <vkpose/bop.h>

#include "src/io/bop_dataset.h"
#include "src/metrics/pvn3d_metrics.h"

namespace vkpose::bop {

BopDatasetOptions options_of(const Dataset& data);
Accuracy accuracy_of(const Pvn3dScores& scores);

}  // namespace vkpose::bop
