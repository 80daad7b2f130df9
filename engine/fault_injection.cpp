#include "engine/fault_injection.h"

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <string>

#include "engine/error.h"

namespace vkpose {
namespace {

struct Fault {
  std::atomic<int> point{-1};  // FaultPoint, -1: none
  std::atomic<long> nth{0};
  std::atomic<long> calls{0};
};

Fault& fault() {
  static Fault f;
  return f;
}

void read_environment() {
  const char* env = std::getenv("VKPOSE_INJECT_FAULT");
  if (!env || !*env) return;
  const std::string text = env;
  const size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon == std::string::npos ? text.size() : colon);
  char* end = nullptr;
  const long nth = colon == std::string::npos ? 0 : std::strtol(text.c_str() + colon + 1, &end, 10);
  const int point = kind == "submit" ? int(FaultPoint::Submit) : kind == "alloc" ? int(FaultPoint::Allocate)
                  : kind == "wait"   ? int(FaultPoint::Wait)   : -1;
  if (point < 0 || nth < 1 || !end || *end)
    throw Error("VKPOSE_INJECT_FAULT='" + text + "': expected submit:K, alloc:K or wait:K with K >= 1");
  fault().point = point, fault().nth = nth;
}

std::once_flag g_environment_read;

}  // namespace

VkResult injected_fault(FaultPoint point) {
  std::call_once(g_environment_read, read_environment);
  Fault& f = fault();
  if (f.point.load(std::memory_order_relaxed) != int(point)) return VK_SUCCESS;
  const long call = f.calls.fetch_add(1) + 1;
  if (call < f.nth.load() || (call > f.nth.load() && point != FaultPoint::Allocate)) return VK_SUCCESS;
  switch (point) {
    case FaultPoint::Submit: return VK_ERROR_DEVICE_LOST;
    case FaultPoint::Allocate: return VK_ERROR_OUT_OF_DEVICE_MEMORY;
    case FaultPoint::Wait: return VK_TIMEOUT;
  }
  return VK_SUCCESS;
}

void inject_fault(FaultPoint point, int nth) {
  std::call_once(g_environment_read, [] {});  // the environment's fault no longer applies
  Fault& f = fault();
  f.calls = 0;
  f.nth = nth;
  f.point = nth > 0 ? int(point) : -1;
}

}  // namespace vkpose
