#include "engine/device.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <utility>

#include "engine/device_profiles.h"
#include "engine/error.h"
#include "engine/fault_injection.h"
#include "engine/memory.h"
#include "engine/pipeline.h"
#include "engine/vector_width.h"

namespace vkpose {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";
constexpr const char* kNoDevice =
    "no Vulkan device found. vkpose needs a Vulkan 1.1 driver; on a machine without a GPU install "
    "Mesa's CPU driver lavapipe: `apt-get install mesa-vulkan-drivers libvulkan1` (tools/setup.sh "
    "does this)";

VKAPI_ATTR VkBool32 VKAPI_CALL on_debug_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                VkDebugUtilsMessageTypeFlagsEXT,
                                                const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                void* user) {
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    const char* level = severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning";
    static_cast<Context*>(user)->report_validation_message(std::string("validation ") + level +
                                                           ": " + (data->pMessage ? data->pMessage : ""));
  }
  return VK_FALSE;
}

bool layer_available(const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceLayerProperties(&count, nullptr);
  std::vector<VkLayerProperties> layers(count);
  vkEnumerateInstanceLayerProperties(&count, layers.data());
  return std::any_of(layers.begin(), layers.end(),
                     [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

VkDebugUtilsMessengerCreateInfoEXT messenger_info(void* user) {
  VkDebugUtilsMessengerCreateInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                         VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  info.pfnUserCallback = on_debug_message;
  info.pUserData = user;
  return info;
}

VkInstance create_instance(bool validation, void* user) {
  choose_lavapipe_vector_width();  // before the loader loads lavapipe, which reads it once
  if (validation && !layer_available(kValidationLayer))
    throw Error("VKPOSE_VALIDATION=1 but the Khronos validation layer is not installed "
                "(apt-get install vulkan-validationlayers)");
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "vkpose";
  app.pEngineName = "vkpose";
  app.apiVersion = VK_API_VERSION_1_2;
  std::vector<const char*> layers, extensions;
  VkDebugUtilsMessengerCreateInfoEXT debug = messenger_info(user);
  VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  info.pApplicationInfo = &app;
  // Synchronization validation too: a missing or wrong barrier is reported like any other error.
  const VkValidationFeatureEnableEXT enables[] = {VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
  VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  features.enabledValidationFeatureCount = 1;
  features.pEnabledValidationFeatures = enables;
  features.pNext = &debug;  // the messenger also catches messages from vkCreateInstance itself
  if (validation) {
    layers.push_back(kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
    info.pNext = &features;
  }
  info.enabledLayerCount = uint32_t(layers.size());
  info.ppEnabledLayerNames = layers.data();
  info.enabledExtensionCount = uint32_t(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  VkInstance instance = VK_NULL_HANDLE;
  VkResult r = vkCreateInstance(&info, nullptr, &instance);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER) throw Error(kNoDevice);
  vk_check(r, "vkCreateInstance");
  return instance;
}

DeviceCaps read_caps(VkPhysicalDevice pd, uint32_t index) {
  DeviceCaps c;
  c.index = index;
  // Vulkan 1.1 entry points and structures only on devices that report 1.1 (a 1.0 device gets
  // no subgroup operations; its kernels are then refused, naming what they need), 1.2
  // structures only on 1.2 devices.
  VkPhysicalDeviceProperties basic;
  vkGetPhysicalDeviceProperties(pd, &basic);
  const bool v11 = basic.apiVersion >= VK_API_VERSION_1_1, v12 = basic.apiVersion >= VK_API_VERSION_1_2;
  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  subgroup.pNext = v12 ? &driver : nullptr;
  VkPhysicalDeviceProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  props.pNext = &subgroup;
  if (v11) vkGetPhysicalDeviceProperties2(pd, &props);
  else props.properties = basic;
  const VkPhysicalDeviceProperties& p = props.properties;
  c.name = p.deviceName;
  c.type = p.deviceType;
  c.api_version = p.apiVersion;
  c.vendor_id = p.vendorID;
  c.device_id = p.deviceID;
  c.driver_version = p.driverVersion;
  std::memcpy(c.pipeline_cache_uuid, p.pipelineCacheUUID, VK_UUID_SIZE);
  if (v12) {
    c.driver_id = driver.driverID;
    c.driver_name = driver.driverName;
    c.driver_info = driver.driverInfo;
  }
  const VkPhysicalDeviceLimits& l = p.limits;
  c.max_storage_buffer_range = l.maxStorageBufferRange;
  c.max_texel_buffer_elements = l.maxTexelBufferElements;
  c.max_push_constants_size = l.maxPushConstantsSize;
  c.max_shared_memory = l.maxComputeSharedMemorySize;
  c.max_workgroup_invocations = l.maxComputeWorkGroupInvocations;
  for (int i = 0; i < 3; ++i) {
    c.max_workgroup_count[i] = l.maxComputeWorkGroupCount[i];
    c.max_workgroup_size[i] = l.maxComputeWorkGroupSize[i];
  }
  c.max_per_stage_storage_buffers = l.maxPerStageDescriptorStorageBuffers;
  c.max_per_stage_sampled_images = l.maxPerStageDescriptorSampledImages;
  c.max_per_stage_resources = l.maxPerStageResources;
  c.max_bound_descriptor_sets = l.maxBoundDescriptorSets;
  c.min_storage_buffer_offset_alignment = l.minStorageBufferOffsetAlignment;
  c.min_texel_buffer_offset_alignment = l.minTexelBufferOffsetAlignment;
  c.timestamp_period_ns = l.timestampPeriod;
  if (v11) {
    c.subgroup_size = subgroup.subgroupSize;
    c.subgroup_ops = subgroup.supportedOperations;
    c.subgroup_stages = subgroup.supportedStages;
  }
  c.uniform_texel_formats = true;
  for (VkFormat f : {VK_FORMAT_R32_SFLOAT, VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_R32_SINT, VK_FORMAT_R32G32B32A32_UINT}) {
    VkFormatProperties fp;
    vkGetPhysicalDeviceFormatProperties(pd, f, &fp);
    c.uniform_texel_formats &= (fp.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT) != 0;
  }
  c.uniform_texel_formats_f16 = c.uniform_texel_formats;
  for (VkFormat f : {VK_FORMAT_R16_SFLOAT, VK_FORMAT_R16G16B16A16_SFLOAT}) {
    VkFormatProperties fp;
    vkGetPhysicalDeviceFormatProperties(pd, f, &fp);
    c.uniform_texel_formats_f16 &= (fp.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT) != 0;
  }

  VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDevice16BitStorageFeatures storage16{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_16BIT_STORAGE_FEATURES};
  storage16.pNext = v12 ? &f12 : nullptr;
  VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  features.pNext = &storage16;
  if (v11) {
    vkGetPhysicalDeviceFeatures2(pd, &features);
    c.storage_buffer_16bit = storage16.storageBuffer16BitAccess;
    c.shader_float16 = f12.shaderFloat16;
    c.shader_int8 = f12.shaderInt8;
  } else {
    vkGetPhysicalDeviceFeatures(pd, &features.features);
  }
  c.shader_int16 = features.features.shaderInt16;
  c.shader_int64 = features.features.shaderInt64;
  c.shader_float64 = features.features.shaderFloat64;

  VkPhysicalDeviceMemoryProperties mem;
  vkGetPhysicalDeviceMemoryProperties(pd, &mem);
  for (uint32_t i = 0; i < mem.memoryHeapCount; ++i)
    if (mem.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) c.device_local_bytes += mem.memoryHeaps[i].size;

  uint32_t nq = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, nullptr);
  std::vector<VkQueueFamilyProperties> q(nq);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, q.data());
  for (const auto& f : q)
    if (f.queueFlags & VK_QUEUE_COMPUTE_BIT) {
      c.timestamp_valid_bits = f.timestampValidBits;
      break;
    }
  c.timestamps = c.timestamp_valid_bits > 0 && l.timestampPeriod > 0;
  c.preferences = kernel_preferences_for(c);
  if (c.type != VK_PHYSICAL_DEVICE_TYPE_CPU) {
    // An unprofiled GPU: a 2 s desktop watchdog with margin, and rates below any GPU we target,
    // so long work is split rather than killed. CPU drivers have no watchdog.
    c.submission_budget_ms = 1000;
    c.work_gflops = 100;
    c.work_gbytes_per_s = 20;
  }
  return c;
}

int type_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return std::tolower(ch); });
  return s;
}

// Picks the device named by `selector` (an index or a case-insensitive name substring), or the best
// one: discrete > integrated > virtual > CPU, lavapipe being the CPU fallback.
size_t select_device(const std::vector<DeviceCaps>& devices, const std::string& selector) {
  if (devices.empty()) throw Error(kNoDevice);
  if (!selector.empty()) {
    char* end = nullptr;
    unsigned long index = std::strtoul(selector.c_str(), &end, 10);
    if (end && *end == '\0') {
      if (index >= devices.size())
        throw Error("VKPOSE_DEVICE=" + selector + ": only " + std::to_string(devices.size()) +
                    " Vulkan device(s) present");
      return index;
    }
    for (size_t i = 0; i < devices.size(); ++i)
      if (lower(devices[i].name).find(lower(selector)) != std::string::npos) return i;
    std::string names;
    for (const auto& d : devices) names += " '" + d.name + "'";
    throw Error("VKPOSE_DEVICE=" + selector + " matches no Vulkan device; present:" + names);
  }
  size_t best = 0;
  for (size_t i = 1; i < devices.size(); ++i)
    if (type_rank(devices[i].type) > type_rank(devices[best].type)) best = i;
  return best;
}

std::vector<VkPhysicalDevice> physical_devices(VkInstance instance) {
  uint32_t count = 0;
  vkEnumeratePhysicalDevices(instance, &count, nullptr);
  std::vector<VkPhysicalDevice> pds(count);
  if (count) vk_check(vkEnumeratePhysicalDevices(instance, &count, pds.data()), "vkEnumeratePhysicalDevices");
  return pds;
}

}  // namespace

void Context::narrow_caps(const DeviceCaps& narrower) {
  if (!narrower.within(device_caps_))
    throw Error("capabilities for device '" + device_caps_.name + "' exceed what the device reports");
  caps_ = narrower;
}

ContextOptions ContextOptions::from_environment() {
  ContextOptions o;
  const char* v = std::getenv("VKPOSE_VALIDATION");
  o.validation = v && std::string(v) != "0" && std::string(v) != "";
  if (const char* d = std::getenv("VKPOSE_DEVICE")) o.device_selector = d;
  if (const char* p = std::getenv("VKPOSE_DEVICE_PROFILE")) o.profile = p;
  if (const char* m = std::getenv("VKPOSE_DEVICE_MEMORY_MIB")) {
    char* end = nullptr;
    const unsigned long long mib = std::strtoull(m, &end, 10);
    if (!*m || *end || mib == 0 || mib > (1ull << 24))
      throw Error(std::string("VKPOSE_DEVICE_MEMORY_MIB='") + m + "': expected a whole number of MiB in [1, 16777216]");
    o.memory_budget_bytes = mib << 20;
  }
  return o;
}

std::vector<DeviceCaps> Context::enumerate_devices() {
  VkInstance instance = create_instance(false, nullptr);
  std::vector<DeviceCaps> out;
  auto pds = physical_devices(instance);
  for (uint32_t i = 0; i < pds.size(); ++i) out.push_back(read_caps(pds[i], i));
  vkDestroyInstance(instance, nullptr);
  return out;
}

namespace {
std::mutex g_unclaimed_mutex;
std::vector<std::string> g_unclaimed_messages;
std::atomic<int> g_live_contexts{0};
}  // namespace

Context::Context(const ContextOptions& options) : validation_(options.validation) {
  // An unknown profile fails before any Vulkan object exists.
  const DeviceProfile* profile = options.profile.empty() ? nullptr : &find_device_profile(options.profile);
  {
    TracePhase phase(trace_, "instance");  // loads the loader's drivers and layers
    instance_ = create_instance(validation_, this);
  }
  try {
    TracePhase phase(trace_, "device");
    if (validation_) {
      auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
          vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
      VkDebugUtilsMessengerCreateInfoEXT info = messenger_info(this);
      vk_check(create(instance_, &info, nullptr, &messenger_), "vkCreateDebugUtilsMessengerEXT");
    }
    auto pds = physical_devices(instance_);
    std::vector<DeviceCaps> all;
    for (uint32_t i = 0; i < pds.size(); ++i) all.push_back(read_caps(pds[i], i));
    size_t chosen = select_device(all, options.device_selector);
    physical_device_ = pds[chosen];
    caps_ = profile ? apply_device_profile(all[chosen], *profile) : all[chosen];
    if (options.submission_budget_ms >= 0) caps_.submission_budget_ms = options.submission_budget_ms;
    if (options.memory_budget_bytes)  // the smaller of the asked budget and the device's (profile's)
      caps_.memory_budget_bytes = caps_.memory_budget_bytes ? std::min(caps_.memory_budget_bytes, options.memory_budget_bytes)
                                                            : options.memory_budget_bytes;
    device_caps_ = caps_;

    uint32_t nq = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &nq, nullptr);
    std::vector<VkQueueFamilyProperties> families(nq);
    vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &nq, families.data());
    bool found = false;
    for (uint32_t i = 0; i < nq && !found; ++i)
      if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) queue_family_ = i, found = true;
    if (!found) throw Error("Vulkan device '" + caps_.name + "' has no compute queue");

    float priority = 1.f;
    VkDeviceQueueCreateInfo qinfo{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qinfo.queueFamilyIndex = queue_family_;
    qinfo.queueCount = 1;
    qinfo.pQueuePriorities = &priority;
    // Enable exactly the optional features the capability record found.
    VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    f12.shaderFloat16 = caps_.shader_float16;
    f12.shaderInt8 = caps_.shader_int8;
    VkPhysicalDevice16BitStorageFeatures storage16{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_16BIT_STORAGE_FEATURES};
    storage16.storageBuffer16BitAccess = caps_.storage_buffer_16bit;
    storage16.pNext = caps_.api_version >= VK_API_VERSION_1_2 ? &f12 : nullptr;
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    features.pNext = &storage16;
    VkDeviceCreateInfo dinfo{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    if (caps_.api_version >= VK_API_VERSION_1_1) dinfo.pNext = &features;  // (1.0: none of these)
    dinfo.queueCreateInfoCount = 1;
    dinfo.pQueueCreateInfos = &qinfo;
    vk_check(vkCreateDevice(physical_device_, &dinfo, nullptr, &device_), "vkCreateDevice(" + caps_.name + ")");
    vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
    allocator_ = std::make_unique<Allocator>(physical_device_, device_, caps_);
    if (caps_.memory_budget_bytes) allocator_->set_device_budget(caps_.memory_budget_bytes);
    pipelines_ = std::make_unique<PipelineStore>(device_, caps_, trace_);
  } catch (...) {
    release();
    throw;
  }
  ++g_live_contexts;
}

int Context::unclaimed_validation_messages() {
  std::lock_guard<std::mutex> lock(g_unclaimed_mutex);
  return int(g_unclaimed_messages.size());
}

std::vector<std::string> Context::take_unclaimed_validation_messages() {
  std::lock_guard<std::mutex> lock(g_unclaimed_mutex);
  return std::exchange(g_unclaimed_messages, {});
}

int Context::live_contexts() { return g_live_contexts.load(); }

Context::~Context() {
  const PhaseClock release_clock;
  release();  // first: what vkDestroyDevice reports (objects not destroyed) is taken below too
  release_clock.add_to(trace_, "release (pipelines, pipeline cache write, device, instance)");
  for (std::string& m : take_validation_messages()) {
    std::fprintf(stderr, "vkpose: %s\n", m.c_str());
    std::lock_guard<std::mutex> lock(g_unclaimed_mutex);
    g_unclaimed_messages.push_back(std::move(m));
  }
  if (trace_.enabled()) std::fputs(trace_.summary().c_str(), stderr);
  --g_live_contexts;
}

void Context::release() {
  pipelines_.reset();
  allocator_.reset();
  if (device_) vkDestroyDevice(device_, nullptr);
  device_ = VK_NULL_HANDLE;
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    destroy(instance_, messenger_, nullptr);
    messenger_ = VK_NULL_HANDLE;
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
  instance_ = VK_NULL_HANDLE;
}

VkResult Context::submit(const std::vector<VkSubmitInfo>& batches, VkFence fence) {
  if (VkResult fault = injected_fault(FaultPoint::Submit)) return fault;
  std::lock_guard<std::mutex> lock(queue_mutex_);
  return vkQueueSubmit(queue_, uint32_t(batches.size()), batches.data(), fence);
}

std::vector<std::string> Context::take_validation_messages() {
  std::lock_guard<std::mutex> lock(messages_mutex_);
  return std::exchange(messages_, {});
}

void Context::report_validation_message(std::string message) {
  std::lock_guard<std::mutex> lock(messages_mutex_);
  messages_.push_back(std::move(message));
}

}  // namespace vkpose
