// vkpose's folder in the user's cache, where the pipeline cache and the tuning file live.
#pragma once
#include <string>

namespace vkpose {

// $XDG_CACHE_HOME/vkpose, else $HOME/.cache/vkpose; empty when neither variable names a folder.
std::string vkpose_cache_folder();

}  // namespace vkpose
