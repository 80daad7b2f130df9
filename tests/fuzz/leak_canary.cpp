// Leaks on purpose: CTest's sanitize.leak_canary expects LeakSanitizer to report it, which shows
// that the sanitizer tree's leak checking (ASAN_OPTIONS=detect_leaks=1 on its unit tests) works.
// LeakSanitizer scans stacks and registers conservatively: the block is allocated in a function
// of its own, its address is never printed (printf's frames would leave copies of it), and the
// stack below main is overwritten afterwards, so no stale copy can make the block look reachable.
#include <cstdio>
#include <cstdlib>
#include <cstring>

__attribute__((noinline)) static void leak_a_block() {
  void* volatile leaked = std::malloc(4096);
  leaked = nullptr;
}

__attribute__((noinline)) static void overwrite_the_stack() {
  volatile char scratch[16384];
  std::memset(const_cast<char*>(scratch), 0, sizeof scratch);
}

int main() {
  leak_a_block();
  overwrite_the_stack();
  std::printf("leaked 4096 bytes\n");
  return 0;
}
