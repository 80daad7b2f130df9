#include "engine/tuning_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/json.h"
#include "engine/cache_folder.h"

namespace vkpose {
namespace {

constexpr int kFormatVersion = 1;
constexpr uintmax_t kMaxFileBytes = 16u << 20;  // a tuning of thousands of shapes is a few hundred KiB

int64_t field(const Json& o, const std::string& key, int64_t lo, int64_t hi, const std::string& what) {
  const int64_t v = o.at(key, what).integer(what + "." + key);
  if (v < lo || v > hi)
    throw Error(what + "." + key + " = " + std::to_string(v) + ": expected " + std::to_string(lo) + ".." +
                std::to_string(hi));
  return v;
}

constexpr int64_t kMaxDim = (int64_t(1) << 31) - 1;

GemmShape gemm_shape(const Json& e, const std::string& what) {
  return {field(e, "M", 1, kMaxDim, what), field(e, "N", 1, kMaxDim, what), field(e, "K", 1, kMaxDim, what),
          field(e, "taps", 1, 1 << 16, what), field(e, "batch", 1, 1 << 16, what)};
}

GemmTiling gemm_tile(const Json& e, const std::string& what) {
  const Json& t = e.at("tile", what);
  if (!t.is_array() || t.size() != 5) throw Error(what + ".tile: expected [TM, TN4, XC, LOCAL, UNROLL]");
  auto get = [&](size_t i, int64_t hi) {
    const int64_t v = t[i].integer(what + ".tile");
    if (v < 1 || v > hi) throw Error(what + ".tile: " + std::to_string(v) + " outside 1.." + std::to_string(hi));
    return int(v);
  };
  const GemmTiling tile{get(0, 64), get(1, 16), get(2, 1024), get(3, 1024), get(4, 16)};
  if (tile.local % tile.xc) throw Error(what + ".tile: LOCAL must be a multiple of XC");
  return tile;
}

// The value of e[key] among its two spellings, `a` or `b`.
template <typename T>
T one_of(const Json& e, const char* key, const std::string& what, const char* a, T value_a, const char* b, T value_b) {
  const std::string& v = e.at(key, what).string(what + "." + key);
  if (v == a) return value_a;
  if (v == b) return value_b;
  throw Error(what + "." + key + " '" + v + "': expected " + a + " or " + b);
}

ReadPath read_path(const Json& e, const std::string& what) {
  return one_of(e, "reads", what, "texel", ReadPath::Texel, "storage", ReadPath::Storage);
}

AttentionShape attention_shape(const Json& e, const std::string& what) {
  const AttentionShape s{field(e, "h", 1, 1 << 20, what), field(e, "w", 1, 1 << 20, what),
                         field(e, "channels", 4, 1 << 20, what), field(e, "heads", 1, 1 << 12, what),
                         field(e, "window", 1, 1 << 10, what)};
  if (s.channels % (4 * s.heads)) throw Error(what + ": channels must split into heads of a multiple of 4");
  return s;
}

AttentionQueries attention_queries(const Json& e, const std::string& what) {
  return one_of(e, "queries", what, "one", AttentionQueries::One, "window_row", AttentionQueries::WindowRow);
}

Conv3x3Shape conv3x3_shape(const Json& e, const std::string& what) {
  return {field(e, "h", 1, 1 << 20, what), field(e, "w", 1, 1 << 20, what), field(e, "cin", 4, 1 << 20, what),
          field(e, "cout", 4, 1 << 20, what)};
}

TuningEntry entry(const Json& d, const std::string& what) {
  TuningEntry e;
  e.key.device = d.at("device", what).string(what + ".device");
  e.key.vendor_id = uint32_t(field(d, "vendor_id", 0, UINT32_MAX, what));
  e.key.device_id = uint32_t(field(d, "device_id", 0, UINT32_MAX, what));
  e.key.driver = d.at("driver", what).string(what + ".driver");
  e.key.vector_width = int(field(d, "vector_width", 0, 4096, what));
  e.key.shaders = d.at("shaders", what).string(what + ".shaders");
  e.key.profile = d.at("profile", what).string(what + ".profile");
  e.key.precision = d.at("precision", what).string(what + ".precision");
  const std::vector<Json>& gemm = d.at("gemm", what).array(what + ".gemm");
  for (size_t i = 0; i < gemm.size(); ++i) {
    const std::string w = what + ".gemm[" + std::to_string(i) + "]";
    const GemmShape s = gemm_shape(gemm[i], w);
    if (e.choices.gemm_tiles.count(s)) throw Error(w + ": shape listed twice");
    e.choices.gemm_tiles[s] = gemm_tile(gemm[i], w);
    e.choices.gemm_read_paths[s] = read_path(gemm[i], w);
  }
  const std::vector<Json>& attention = d.at("attention", what).array(what + ".attention");
  for (size_t i = 0; i < attention.size(); ++i) {
    const std::string w = what + ".attention[" + std::to_string(i) + "]";
    const AttentionShape s = attention_shape(attention[i], w);
    if (!e.choices.attention_variants.emplace(s, attention_queries(attention[i], w)).second)
      throw Error(w + ": shape listed twice");
  }
  const std::vector<Json>& conv = d.at("conv3x3", what).array(what + ".conv3x3");
  for (size_t i = 0; i < conv.size(); ++i) {
    const std::string w = what + ".conv3x3[" + std::to_string(i) + "]";
    const Conv3x3Shape s = conv3x3_shape(conv[i], w);
    if (!e.choices.conv3x3_winograd.emplace(s, conv[i].at("winograd", w).boolean(w + ".winograd")).second)
      throw Error(w + ": shape listed twice");
  }
  return e;
}

std::string read_whole(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(path + ": not a regular file");
  if (std::filesystem::file_size(path, ec) > kMaxFileBytes) throw Error(path + ": larger than 16 MiB");
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  if (!f) throw Error(path + ": cannot read");
  return s.str();
}

}  // namespace

std::string TuningKey::str() const {
  return "'" + device + "' (" + std::to_string(vendor_id) + ":" + std::to_string(device_id) + "), driver " + driver +
         (vector_width ? ", " + std::to_string(vector_width) + "-bit vectors" : "") + ", shaders " + shaders +
         (profile.empty() ? "" : ", profile " + profile) + ", precision " + precision;
}

size_t TunedChoices::size() const {
  size_t gemm = gemm_tiles.size();
  for (const auto& [s, r] : gemm_read_paths) gemm += !gemm_tiles.count(s);
  return gemm + attention_variants.size() + conv3x3_winograd.size();
}

void TunedChoices::apply_to(KernelPreferences& k) const {
  for (const auto& [s, t] : gemm_tiles) k.gemm_tiles[s] = t;
  for (const auto& [s, r] : gemm_read_paths) k.gemm_read_paths[s] = r;
  for (const auto& [s, q] : attention_variants) k.attention_variants[s] = q;
  for (const auto& [s, wino] : conv3x3_winograd) k.conv3x3_winograd[s] = wino;
}

std::vector<TuningEntry> parse_tuning(const std::string& text, const std::string& source) {
  const Json root = Json::parse(text, source);
  if (!root.is_object()) throw Error(source + ": expected a JSON object");
  const int64_t version = root.at("vkpose_tuning", source).integer(source + ": vkpose_tuning");
  if (version != kFormatVersion)
    throw Error(source + ": tuning format " + std::to_string(version) + ", this build reads " + std::to_string(kFormatVersion));
  std::vector<TuningEntry> out;
  std::set<TuningKey> seen;
  const std::vector<Json>& devices = root.at("devices", source).array(source + ": devices");
  for (size_t i = 0; i < devices.size(); ++i) {
    TuningEntry e = entry(devices[i], source + ": devices[" + std::to_string(i) + "]");
    if (!seen.insert(e.key).second) throw Error(source + ": devices[" + std::to_string(i) + "]: device listed twice");
    out.push_back(std::move(e));
  }
  return out;
}

std::string tuning_json(const std::vector<TuningEntry>& entries) {
  std::ostringstream s;
  s << "{\"vkpose_tuning\": " << kFormatVersion << ", \"devices\": [";
  for (size_t i = 0; i < entries.size(); ++i) {
    const TuningEntry& e = entries[i];
    s << (i ? ",\n" : "\n") << "  {\"device\": " << json_quote(e.key.device) << ", \"vendor_id\": " << e.key.vendor_id
      << ", \"device_id\": " << e.key.device_id << ", \"driver\": " << json_quote(e.key.driver)
      << ", \"vector_width\": " << e.key.vector_width << ", \"shaders\": " << json_quote(e.key.shaders)
      << ", \"profile\": " << json_quote(e.key.profile) << ", \"precision\": " << json_quote(e.key.precision)
      << ",\n   \"gemm\": [";
    const char* sep = "\n";
    for (const auto& [g, t] : e.choices.gemm_tiles) {
      const auto r = e.choices.gemm_read_paths.find(g);
      const bool storage = r != e.choices.gemm_read_paths.end() && r->second == ReadPath::Storage;
      s << sep << "    {\"M\": " << g.M << ", \"N\": " << g.N << ", \"K\": " << g.K << ", \"taps\": " << g.taps
        << ", \"batch\": " << g.batch << ", \"tile\": [" << t.tm << ", " << t.tn4 << ", " << t.xc << ", " << t.local
        << ", " << t.unroll << "], \"reads\": \"" << (storage ? "storage" : "texel") << "\"}";
      sep = ",\n";
    }
    s << "],\n   \"attention\": [";
    sep = "\n";
    for (const auto& [a, q] : e.choices.attention_variants) {
      s << sep << "    {\"h\": " << a.h << ", \"w\": " << a.w << ", \"channels\": " << a.channels << ", \"heads\": "
        << a.heads << ", \"window\": " << a.window << ", \"queries\": \""
        << (q == AttentionQueries::One ? "one" : "window_row") << "\"}";
      sep = ",\n";
    }
    s << "],\n   \"conv3x3\": [";
    sep = "\n";
    for (const auto& [c, wino] : e.choices.conv3x3_winograd) {
      s << sep << "    {\"h\": " << c.h << ", \"w\": " << c.w << ", \"cin\": " << c.cin << ", \"cout\": " << c.cout
        << ", \"winograd\": " << (wino ? "true" : "false") << "}";
      sep = ",\n";
    }
    s << "]}";
  }
  s << "\n]}\n";
  return s.str();
}

std::string default_tuning_path() {
  if (const char* file = std::getenv("VKPOSE_TUNING_FILE"); file && *file) return file;
  const std::string dir = vkpose_cache_folder();
  return dir.empty() ? "" : dir + "/tuning.json";
}

LoadedTuning load_tuning(const std::string& path, const TuningKey& key) {
  LoadedTuning out;
  out.path = path;
  std::error_code ec;
  if (path.empty() || !std::filesystem::exists(path, ec)) return out;
  std::vector<TuningEntry> entries;
  try {
    entries = parse_tuning(read_whole(path), path);
  } catch (const std::exception& e) {
    out.status = LoadedTuning::Status::Corrupt;
    out.warning = "the tuning file is unreadable (" + std::string(e.what()) + "); using the kernel rules";
    return out;
  }
  for (TuningEntry& e : entries)
    if (e.key == key) {
      out.status = LoadedTuning::Status::Used;
      out.choices = std::move(e.choices);
      return out;
    }
  out.status = LoadedTuning::Status::Stale;
  out.warning = "the tuning file " + path + " has no tuning for " + key.str() +
                " (another device, driver or build: run `vkpose tune`); using the kernel rules";
  return out;
}

namespace {

// An exclusive flock on a folder while it lives (none when the folder cannot be opened: then
// concurrent writers may lose each other's entries, but each still writes a whole file).
class FolderLock {
 public:
  explicit FolderLock(const std::filesystem::path& folder)
      : fd_(::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC)) {
    if (fd_ >= 0)
      while (::flock(fd_, LOCK_EX) != 0 && errno == EINTR) {}
  }
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);  // closing releases the lock
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_;
};

}  // namespace

void save_tuning(const std::string& path, const TuningEntry& entry) {
  if (path.empty()) throw Error("no tuning file: set XDG_CACHE_HOME or HOME, or give --tuning FILE");
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  const FolderLock lock(parent);
  std::vector<TuningEntry> entries;
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    try {
      entries = parse_tuning(read_whole(path), path);
    } catch (const std::exception&) {
      entries.clear();  // a corrupt file is replaced
    }
  }
  std::erase_if(entries, [&](const TuningEntry& e) { return e.key == entry.key; });
  entries.push_back(entry);
  // Write then rename, so concurrent processes never read a half-written file (the name is the
  // writer's own: its process and a count of this process's writes).
  static std::atomic<uint64_t> writes{0};
  const std::string tmp = path + ".tmp" + std::to_string(::getpid()) + "." + std::to_string(writes++);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << tuning_json(entries);
    f.close();
    if (!f) {
      std::filesystem::remove(tmp, ec);
      throw Error(path + ": cannot write the tuning file");
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(path + ": cannot replace the tuning file");
  }
}

}  // namespace vkpose
