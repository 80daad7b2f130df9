// The one range check of a weights file's model description (vkpose.config, vkpose.objects),
// run by ModelWeights::load before anything is sized from it. The ranges are documented in
// weights_converter/README.md ("Allowed values"); a value outside them is a one-line Error
//   "<file> vkpose.config: 'fill_max_depth' = nan, allowed: a finite number in (0, 100] (metres)".
#pragma once
#include <string>
#include <vector>

#include "models/format/model_weights.h"

namespace vkpose {

// `source` names the file and the metadata key, e.g. "ape.vkpw vkpose.config".
void validate_model_config(const ModelConfig& c, const std::string& source);
// Every object against the (validated) configuration.
void validate_model_objects(const std::vector<ObjectInfo>& objects, const ModelConfig& c, const std::string& source);

}  // namespace vkpose
