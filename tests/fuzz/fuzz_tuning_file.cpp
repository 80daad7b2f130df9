// The tuning file (engine/tuning_file.h): parse_tuning on any text; what parses must write back
// (tuning_json) to text that parses to the same entries.
#include <cstdlib>
#include <string>

#include "engine/tuning_file.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  vkpose::fuzz::expect_clean([&] {
    const std::vector<vkpose::TuningEntry> entries = vkpose::parse_tuning(text, "fuzz");
    const std::vector<vkpose::TuningEntry> again = vkpose::parse_tuning(vkpose::tuning_json(entries), "written");
    if (again.size() != entries.size()) std::abort();
    for (size_t i = 0; i < entries.size(); ++i)
      if (!(again[i].key == entries[i].key) || !(again[i].choices == entries[i].choices)) std::abort();
  });
  return 0;
}
