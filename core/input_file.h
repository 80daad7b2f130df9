// The check every reader makes before it opens a file: the path must name an existing regular
// file. A FIFO would block the open, a device (/dev/zero) never ends, and a directory reads as
// empty, so each is refused by stat() before anything is opened.
#pragma once
#include <string>

namespace vkpose {

// Throws "<path>: <what> not found" or "<path>: <what> is a directory/FIFO/device, not a
// regular file".
void require_regular_file(const std::string& path, const std::string& what);

}  // namespace vkpose
