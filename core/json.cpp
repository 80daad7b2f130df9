#include "core/json.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/input_file.h"
#include "core/numbers.h"

namespace vkpose {

class JsonParser {
 public:
  JsonParser(const std::string& text, const std::string& source) : s_(text), source_(source) {}

  Json document() {
    Json v = value(0);
    skip_ws();
    if (pos_ != s_.size()) fail("trailing characters after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(source_ + ": malformed JSON at byte " + std::to_string(pos_) + ": " + what);
  }
  void skip_ws() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\n' || s_[pos_] == '\r' || s_[pos_] == '\t')) ++pos_;
  }
  char peek() {
    skip_ws();
    if (pos_ >= s_.size()) fail("unexpected end of input");
    return s_[pos_];
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  bool literal(const char* word) {
    size_t n = std::char_traits<char>::length(word);
    if (s_.compare(pos_, n, word) == 0) {
      pos_ += n;
      return true;
    }
    return false;
  }

  Json value(int depth) {
    if (depth > 256) fail("nesting too deep");
    Json v;
    char c = peek();
    if (c == '{') {
      v.type_ = Json::Type::Object;
      ++pos_;
      if (peek() == '}') return ++pos_, v;
      while (true) {
        if (peek() != '"') fail("expected a string key");
        std::string key = string_literal();
        expect(':');
        v.object_[key] = value(depth + 1);
        if (peek() == ',') { ++pos_; continue; }
        expect('}');
        return v;
      }
    }
    if (c == '[') {
      v.type_ = Json::Type::Array;
      ++pos_;
      if (peek() == ']') return ++pos_, v;
      while (true) {
        v.array_.push_back(value(depth + 1));
        if (peek() == ',') { ++pos_; continue; }
        expect(']');
        return v;
      }
    }
    if (c == '"') {
      v.type_ = Json::Type::String;
      v.string_ = string_literal();
      return v;
    }
    if (literal("true")) { v.type_ = Json::Type::Bool; v.bool_ = true; return v; }
    if (literal("false")) { v.type_ = Json::Type::Bool; return v; }
    if (literal("null")) return v;
    if (literal("NaN")) { v.type_ = Json::Type::Number; v.number_ = NAN; return v; }  // Python's json writes these
    if (literal("Infinity")) { v.type_ = Json::Type::Number; v.number_ = INFINITY; return v; }
    if (literal("-Infinity")) { v.type_ = Json::Type::Number; v.number_ = -INFINITY; return v; }
    if (c == '-' || (c >= '0' && c <= '9')) {  // RFC 8259 number: no hex, no leading '+'
      size_t end = pos_ + 1;
      while (end < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[end])) || s_[end] == '.' || s_[end] == 'e' ||
                                 s_[end] == 'E' || s_[end] == '+' || s_[end] == '-'))
        ++end;
      v.type_ = Json::Type::Number;
      if (!parse_decimal(std::string_view(s_).substr(pos_, end - pos_), &v.number_))
        fail("bad number '" + s_.substr(pos_, end - pos_) + "'");
      pos_ = end;
      return v;
    }
    fail(std::string("unexpected character '") + c + "'");
  }

  std::string string_literal() {
    expect('"');
    std::string out;
    while (true) {
      if (pos_ >= s_.size()) fail("unterminated string");
      char c = s_[pos_++];
      if (c == '"') return out;
      if (c != '\\') { out += c; continue; }
      if (pos_ >= s_.size()) fail("unterminated escape");
      char e = s_[pos_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          if (pos_ + 4 > s_.size()) fail("short \\u escape");
          unsigned cp = unsigned(std::strtoul(s_.substr(pos_, 4).c_str(), nullptr, 16));
          pos_ += 4;
          if (cp < 0x80) out += char(cp);
          else if (cp < 0x800) out += char(0xC0 | (cp >> 6)), out += char(0x80 | (cp & 0x3F));
          else out += char(0xE0 | (cp >> 12)), out += char(0x80 | ((cp >> 6) & 0x3F)), out += char(0x80 | (cp & 0x3F));
          break;
        }
        default: fail("bad escape");
      }
    }
  }

  const std::string& s_;
  std::string source_;
  size_t pos_ = 0;
};

Json Json::parse(const std::string& text, const std::string& source) { return JsonParser(text, source).document(); }

Json Json::parse_file(const std::string& path) {
  require_regular_file(path, "JSON file");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open file");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse(ss.str(), path);
}

namespace {
[[noreturn]] void type_error(const std::string& what, const char* want) { throw InputError(what + ": expected " + want); }
}  // namespace

double Json::number(const std::string& what) const {
  if (type_ != Type::Number) type_error(what, "a number");
  return number_;
}

int64_t Json::integer(const std::string& what) const {
  double d = number(what);
  if (d != std::floor(d) || std::abs(d) > 9.0e15) type_error(what, "an integer");
  return int64_t(d);
}

bool Json::boolean(const std::string& what) const {
  if (type_ != Type::Bool) type_error(what, "true or false");
  return bool_;
}

const std::string& Json::string(const std::string& what) const {
  if (type_ != Type::String) type_error(what, "a string");
  return string_;
}

const std::vector<Json>& Json::array(const std::string& what) const {
  if (type_ != Type::Array) type_error(what, "an array");
  return array_;
}

const std::map<std::string, Json>& Json::object(const std::string& what) const {
  if (type_ != Type::Object) type_error(what, "an object");
  return object_;
}

bool Json::has(const std::string& key) const { return type_ == Type::Object && object_.count(key); }

const Json& Json::at(const std::string& key, const std::string& what) const {
  const std::string prefix = what.empty() ? "" : what + ": ";
  if (type_ != Type::Object) throw InputError(prefix + "JSON value is not an object (looking up '" + key + "')");
  auto it = object_.find(key);
  if (it == object_.end()) throw InputError(prefix + "missing key '" + key + "'");
  return it->second;
}

const Json& Json::operator[](size_t i) const {
  if (type_ != Type::Array || i >= array_.size()) throw InputError("JSON array index " + std::to_string(i) + " out of range");
  return array_[i];
}

size_t Json::size() const { return type_ == Type::Array ? array_.size() : type_ == Type::Object ? object_.size() : 0; }

std::vector<double> Json::numbers(const std::string& what) const {
  std::vector<double> out;
  for (const Json& v : array(what)) out.push_back(v.number(what));
  return out;
}

std::string json_quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += c;
    else if (c == '\n') o += "\\n";
    else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      o += buf;
    } else o += c;
  }
  return o + "\"";
}

}  // namespace vkpose
