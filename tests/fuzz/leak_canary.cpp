// Leaks on purpose: CTest's sanitize.leak_canary expects LeakSanitizer to report it, which shows
// that the sanitizer tree's leak checking (ASAN_OPTIONS=detect_leaks=1 on its unit tests) works.
#include <cstdio>
#include <cstdlib>

int main() {
  void* volatile leaked = std::malloc(4096);
  std::printf("leaked 4096 bytes at %p\n", leaked);
  leaked = nullptr;
  return 0;
}
