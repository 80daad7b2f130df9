// Strict numbers (core/numbers.h), the option parser's rules, JSON strings and keys, SHA-256.
#include <gtest/gtest.h>

#include "core/error.h"
#include "src/cli/options.h"
#include "core/json.h"
#include "core/numbers.h"
#include "models/format/sha256.h"

namespace vkpose {
namespace {

TEST(StrictNumbers, DecimalOnly) {
  double v = 0;
  for (const char* ok : {"0", "-0.5", "572.4114", "1e-3", "2E5", "10"}) EXPECT_TRUE(parse_decimal(ok, &v)) << ok;
  EXPECT_TRUE(parse_decimal("-12.5e1", &v));
  EXPECT_EQ(v, -125);
  for (const char* bad : {"", "0x10", "1,", "1 ", " 1", "+1", "inf", "-inf", "nan", "1e400", "1.2.3", "-", "e5", "1e"})
    EXPECT_FALSE(parse_decimal(bad, &v)) << bad;
}

TEST(StrictNumbers, IntegersInRange) {
  int64_t v = 0;
  EXPECT_TRUE(parse_integer("4294967295", 0, UINT32_MAX, &v));
  EXPECT_EQ(v, 4294967295);
  for (const char* bad : {"-1", "4294967296", "0.5", "1e3", "0x10", "", "7 "}) EXPECT_FALSE(parse_integer(bad, 0, UINT32_MAX, &v)) << bad;
}

TEST(OptionParser, RepeatedOptionsAndFlagsAreErrors) {
  EXPECT_THROW(Options({"--a", "1", "--a", "2"}, {"--a"}), std::runtime_error);
  EXPECT_THROW(Options({"--f", "--f"}, {}, {"--f"}), std::runtime_error);
  EXPECT_NO_THROW(Options({"--a", "1", "--f"}, {"--a"}, {"--f"}));
}

TEST(OptionParser, NumbersAndIntegersAreStrict) {
  const Options o({"--x", "0x10", "--seed", "-1", "--n", "12"}, {"--x", "--seed", "--n"});
  EXPECT_THROW(o.number("--x", 0), std::runtime_error);
  EXPECT_THROW(o.integer("--seed", 0, 0, UINT32_MAX), std::runtime_error);
  EXPECT_EQ(o.integer("--n", 0, 0, 100), 12);
  EXPECT_EQ(o.integer("--absent", 7, 0, 100), 7);
}

TEST(OptionParser, OutputEqualToAnInputIsRefused) {
  const Options o({"--depth", "/tmp/../tmp/d.png", "--overlay", "/tmp/d.png"}, {"--depth", "--overlay"});
  EXPECT_THROW(o.require_distinct("--overlay", {"--depth"}), std::runtime_error);
  const Options p({"--depth", "a.png", "--overlay", "b.png"}, {"--depth", "--overlay"});
  EXPECT_NO_THROW(p.require_distinct("--overlay", {"--depth"}));
}

TEST(Json, NumbersAreStrictAndKeysNamed) {
  EXPECT_THROW(Json::parse("[0x10]", "t"), Error);
  EXPECT_THROW(Json::parse("[+1]", "t"), Error);
  EXPECT_THROW(Json::parse("[1e999]", "t"), Error);
  EXPECT_EQ(Json::parse("[-1.5e2]", "t")[0].number(), -150);
  try {
    Json::parse("{}", "t").at("data_offsets", "f.vkpw: tensor 'x'");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "f.vkpw: tensor 'x': missing key 'data_offsets'");
  }
  EXPECT_EQ(json_quote("a\"b\\c\n\x01"), "\"a\\\"b\\\\c\\n\\u0001\"");
  EXPECT_EQ(Json::parse(json_quote("a\"b\\c\n"), "t").string(), "a\"b\\c\n");
}

TEST(Sha256, KnownVectors) {
  auto hex = [](const std::string& s) { return sha256_hex(reinterpret_cast<const uint8_t*>(s.data()), s.size()); };
  EXPECT_EQ(hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(hex(std::string(1000, 'a')), "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
}

}  // namespace
}  // namespace vkpose
