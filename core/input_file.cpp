#include "core/input_file.h"

#include <cerrno>
#include <cstring>
#include <sys/stat.h>

#include "core/error.h"

namespace vkpose {

void require_regular_file(const std::string& path, const std::string& what) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
    throw InputError(path + ": " + what + (errno == ENOENT ? " not found" : std::string(" cannot be read (") + std::strerror(errno) + ")"));
  if (S_ISREG(st.st_mode)) return;
  const char* kind = S_ISDIR(st.st_mode) ? "a directory" : S_ISFIFO(st.st_mode) ? "a FIFO"
                     : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device" : S_ISSOCK(st.st_mode) ? "a socket" : "special";
  throw InputError(path + ": " + what + " is " + kind + ", not a regular file");
}

}  // namespace vkpose
