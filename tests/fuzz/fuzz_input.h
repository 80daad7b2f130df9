// What every fuzz target shares: the input written to a file of this process (the readers take
// paths), and the rule that a vkpose::Error is the expected answer to a bad input; anything
// else (a crash, a sanitizer report, another exception, a hang, an allocation past
// -rss_limit_mb) is a finding.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>
#include <unistd.h>

#include "core/error.h"

namespace vkpose::fuzz {

// Writes data to /tmp/vkpose-fuzz-<pid><suffix> (one file per process, rewritten each run).
inline std::string write_input(const uint8_t* data, size_t size, const char* suffix) {
  const std::string path = "/tmp/vkpose-fuzz-" + std::to_string(getpid()) + suffix;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) std::abort();
  return path;
}

template <class F>
void expect_clean(F&& f) {
  try {
    f();
  } catch (const Error&) {
  }
}

}  // namespace vkpose::fuzz
