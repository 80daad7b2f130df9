// `vkpose score --bop DIR --results R.csv [--split test] [--targets test_targets_bop19.json]
//  [--models models_eval] [--errors mssd,mspd,add,adi,ad]`: scores a BOP'19 results CSV with
// bop_toolkit's MSSD/MSPD/ADD/ADI/AD recalls and AR, and the PVN3D-style ADD(S) accuracy at
// 0.1·d and AUC up to 0.1 m, per object and overall, printed to stdout.
#pragma once
#include <string>
#include <vector>

namespace vkpose {

// Returns the exit code; throws vkpose::Error with a one-line message on bad input.
int cmd_score(const std::vector<std::string>& args);

}  // namespace vkpose
