// The .vkpw / safetensors reader and the model-weights validation, on the committed tiny model
// and on malformed variants of it written by a small writer below.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "core/error.h"
#include "core/json.h"
#include "models/format/model_weights.h"
#include "tests/test_data.h"

namespace vkpose::test {
namespace {

namespace fs = std::filesystem;
const std::string kTinyModel = test_data_dir() + "/tiny/model.vkpw";

struct Entry {
  std::string name, dtype;
  Shape shape;
  std::vector<uint8_t> bytes;
};

std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o;
}

// Writes a safetensors file: header JSON, 64-byte aligned tensors.
void write_file(const std::string& path, const std::vector<Entry>& entries, const std::map<std::string, std::string>& meta) {
  std::string header = "{\"__metadata__\":{";
  bool first = true;
  for (const auto& [k, v] : meta) {
    header += (first ? "" : ",") + std::string("\"") + json_escape(k) + "\":\"" + json_escape(v) + "\"";
    first = false;
  }
  header += "}";
  std::vector<uint8_t> blob;
  for (const Entry& e : entries) {
    while (blob.size() % 64) blob.push_back(0);
    size_t begin = blob.size();
    blob.insert(blob.end(), e.bytes.begin(), e.bytes.end());
    header += ",\"" + e.name + "\":{\"dtype\":\"" + e.dtype + "\",\"shape\":[";
    for (size_t i = 0; i < e.shape.size(); ++i) header += (i ? "," : "") + std::to_string(e.shape[i]);
    header += "],\"data_offsets\":[" + std::to_string(begin) + "," + std::to_string(blob.size()) + "]}";
  }
  header += "}";
  while ((8 + header.size()) % 64) header += ' ';
  std::ofstream f(path, std::ios::binary);
  uint64_t n = header.size();
  f.write(reinterpret_cast<const char*>(&n), 8);
  f.write(header.data(), std::streamsize(header.size()));
  f.write(reinterpret_cast<const char*>(blob.data()), std::streamsize(blob.size()));
}

class WeightsFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto f = TensorFile::open(kTinyModel);
    meta_ = f->metadata();
    for (const FileTensor& t : f->tensors())
      entries_.push_back({t.name, file_dtype_name(t.dtype), t.shape, std::vector<uint8_t>(t.data, t.data + t.bytes)});
    dir_ = fs::temp_directory_path() / ("vkpose-weights-test-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Writes a modified copy of the tiny model and returns the error loading it gives.
  std::string load_error(const std::function<void(std::vector<Entry>&, std::map<std::string, std::string>&)>& edit) {
    auto entries = entries_;
    auto meta = meta_;
    edit(entries, meta);
    const std::string path = (dir_ / "edited.vkpw").string();
    write_file(path, entries, meta);
    try {
      ModelWeights::load(path);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  Entry& find(std::vector<Entry>& es, const std::string& name) {
    for (Entry& e : es)
      if (e.name == name) return e;
    throw std::runtime_error("no " + name);
  }

  std::vector<Entry> entries_;
  std::map<std::string, std::string> meta_;
  fs::path dir_;
};

TEST_F(WeightsFileTest, LoadsTheTinyModel) {
  ModelWeights w = ModelWeights::load(kTinyModel);
  EXPECT_EQ(w.config().name, "tiny");
  EXPECT_EQ(w.config().n_classes, 2);
  EXPECT_EQ(w.tensor_count(), expected_tensors(w.config()).size());
  ASSERT_EQ(w.objects().size(), 1u);
  EXPECT_EQ(w.objects()[0].keypoints.size(), 8u);
  EXPECT_GT(w.objects()[0].diameter, 0.01);
  EXPECT_EQ(w.tensor("swin_ffb.patch_embed.projection.weight").shape,
            (Shape{4, 4, 3, int64_t(w.config().embed_dim)}));
  EXPECT_NE(w.summary().find("tiny"), std::string::npos);
}

TEST_F(WeightsFileTest, RewrittenCopyLoads) {  // the writer itself is sound, so the errors below are real
  EXPECT_EQ(load_error([](auto&, auto&) {}), "");
}

TEST_F(WeightsFileTest, MissingFile) {
  try {
    ModelWeights::load((dir_ / "nope.vkpw").string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nope.vkpw"), std::string::npos) << e.what();
  }
}

TEST_F(WeightsFileTest, TruncatedFileNamesTheFile) {
  const std::string path = (dir_ / "truncated.vkpw").string();
  fs::copy_file(kTinyModel, path);
  for (uintmax_t size : {uintmax_t(0), uintmax_t(5), uintmax_t(100), fs::file_size(path) - 1000}) {
    fs::resize_file(path, size);
    try {
      ModelWeights::load(path);
      FAIL() << "truncated to " << size << " bytes loaded";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("truncated.vkpw"), std::string::npos) << e.what();
    }
  }
}

TEST_F(WeightsFileTest, CorruptHeaderIsAnError) {
  const std::string path = (dir_ / "corrupt.vkpw").string();
  fs::copy_file(kTinyModel, path);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(8);
    f.write("[[[", 3);
  }
  EXPECT_THROW(ModelWeights::load(path), Error);
}

TEST_F(WeightsFileTest, WrongShapeNamesTheTensor) {
  const std::string name = "swin_ffb.stages.1.blocks.0.attn.w_msa.qkv.weight";
  std::string err = load_error([&](auto& es, auto&) {
    Entry& e = find(es, name);
    e.shape = {e.shape[1], e.shape[0]};  // transposed: same bytes, wrong layout
  });
  EXPECT_NE(err.find(name), std::string::npos) << err;
}

TEST_F(WeightsFileTest, MissingAndExtraTensorsAreAllListed) {
  std::string err = load_error([&](auto& es, auto&) {
    es.erase(es.begin() + 3);
    es.erase(es.begin() + 10);
    es.push_back({"psp_head.conv_seg.weight", "F32", {4}, std::vector<uint8_t>(16)});
  });
  EXPECT_NE(err.find("3 tensor(s)"), std::string::npos) << err;
  EXPECT_NE(err.find("missing " + entries_[3].name), std::string::npos) << err;
  EXPECT_NE(err.find("missing " + entries_[11].name), std::string::npos) << err;
  EXPECT_NE(err.find("unexpected psp_head.conv_seg.weight"), std::string::npos) << err;
}

TEST_F(WeightsFileTest, NaNWeightNamesTheTensor) {
  const std::string name = "rndla_ds_stages.1.lfa.mlp2.conv.weight";
  std::string err = load_error([&](auto& es, auto&) {
    float nan = std::nanf("");
    std::memcpy(find(es, name).bytes.data() + 4, &nan, 4);
  });
  EXPECT_NE(err.find(name), std::string::npos) << err;
  EXPECT_NE(err.find("NaN"), std::string::npos) << err;
}

TEST_F(WeightsFileTest, CheckpointOfAnotherClassCountIsRejected) {
  // A YCB-sized seg head in a file whose configuration says LineMod's 2 classes.
  std::string err = load_error([&](auto& es, auto&) {
    for (const char* n : {"rgbd_seg_layer.3.conv.weight", "rgbd_seg_layer.3.conv.bias"}) {
      Entry& e = find(es, n);
      e.shape.back() = 22;
      e.bytes.resize(size_t(numel(e.shape)) * 4);
    }
  });
  EXPECT_NE(err.find("rgbd_seg_layer.3.conv.weight"), std::string::npos) << err;
  EXPECT_NE(err.find("2 classes"), std::string::npos) << err;
}

TEST_F(WeightsFileTest, OverlappingOrOutOfRangeDataIsAnError) {
  const std::string path = (dir_ / "overlap.vkpw").string();
  std::string header = "{\"a\":{\"dtype\":\"F32\",\"shape\":[4],\"data_offsets\":[0,16]},"
                       "\"b\":{\"dtype\":\"F32\",\"shape\":[4],\"data_offsets\":[8,24]}}";
  auto write = [&](const std::string& h, size_t blob) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    uint64_t n = h.size();
    f.write(reinterpret_cast<const char*>(&n), 8);
    f << h << std::string(blob, '\0');
  };
  write(header, 32);
  try {
    TensorFile::open(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos) << e.what();
  }
  write("{\"a\":{\"dtype\":\"F32\",\"shape\":[4],\"data_offsets\":[0,16]}}", 8);
  EXPECT_THROW(TensorFile::open(path), Error);
  write("{\"a\":{\"dtype\":\"F32\",\"shape\":[5],\"data_offsets\":[0,16]}}", 16);
  EXPECT_THROW(TensorFile::open(path), Error);
  write("{\"a\":{\"dtype\":\"Q7\",\"shape\":[4],\"data_offsets\":[0,16]}}", 16);
  EXPECT_THROW(TensorFile::open(path), Error);
  // Element counts that overflow 64 bits (or wrap the byte count to the range's size).
  write("{\"a\":{\"dtype\":\"U8\",\"shape\":[4503599627370497,4096],\"data_offsets\":[0,4096]}}", 4096);
  EXPECT_THROW(TensorFile::open(path), Error);
  write("{\"a\":{\"dtype\":\"F64\",\"shape\":[1125899906842624,2048],\"data_offsets\":[0,0]}}", 16);
  EXPECT_THROW(TensorFile::open(path), Error);
  // An empty tensor between two overlapping ones does not hide the overlap.
  write("{\"a\":{\"dtype\":\"F32\",\"shape\":[25],\"data_offsets\":[0,100]},"
        "\"z\":{\"dtype\":\"F32\",\"shape\":[0],\"data_offsets\":[50,50]},"
        "\"b\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[60,68]}}", 128);
  EXPECT_THROW(TensorFile::open(path), Error);
}

TEST_F(WeightsFileTest, GoldenFileOpens) {
  auto g = TensorFile::open(test_data_dir() + "/tiny/golden.safetensors");
  EXPECT_TRUE(g->has("net.swin.out0"));
  EXPECT_TRUE(g->has("pre.choose"));
  EXPECT_GT(g->get("net.head.pred_kp_ofs").numel(), 0);
}

TEST(Json, ParsesAndReportsErrors) {
  Json j = Json::parse(R"({"a": [1, 2.5, -3e2], "b": {"c": "x\ny"}, "d": true, "e": null})", "test");
  EXPECT_EQ(j.at("a").numbers(), (std::vector<double>{1, 2.5, -300}));
  EXPECT_EQ(j.at("b").at("c").string(), "x\ny");
  EXPECT_TRUE(j.at("d").boolean());
  EXPECT_TRUE(j.at("e").is_null());
  EXPECT_THROW(Json::parse("{\"a\": }", "test"), Error);
  EXPECT_THROW(Json::parse("[1, 2", "test"), Error);
  EXPECT_THROW(j.at("zz"), Error);
  EXPECT_THROW(j.at("a").string("a"), Error);
}

}  // namespace
}  // namespace vkpose::test

namespace vkpose::test {
namespace {
TEST(FullWeights, ConvertedLineModCheckpointLoads) {
  // Generated by the golden.lm CTest fixture from an official-format 38 M-parameter checkpoint.
  ModelWeights w = ModelWeights::load(golden_lm_dir() + "/model.vkpw");
  EXPECT_EQ(w.config().embed_dim, 96);
  EXPECT_EQ(w.config().depths, (std::vector<int>{2, 2, 6, 2}));
  EXPECT_EQ(w.config().n_points, 19200);
  EXPECT_EQ(w.tensor("psp_head.fpn_bottleneck.conv.weight").shape, (Shape{3, 3, 1024, 256}));
  EXPECT_EQ(w.tensor("kp_ofst_layer.3.conv.weight").shape, (Shape{128, 24}));
  EXPECT_EQ(w.tensor_count(), expected_tensors(w.config()).size());
}
}  // namespace
}  // namespace vkpose::test
