// A small JSON reader (RFC 8259 subset: no \u surrogate pairs beyond the BMP) for weights-file
// headers, camera files and BOP annotations. Errors name the source and the byte offset.
#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace vkpose {

class Json {
 public:
  enum class Type { Null, Bool, Number, String, Array, Object };

  Json() = default;
  static Json parse(const std::string& text, const std::string& source);
  static Json parse_file(const std::string& path);

  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::Null; }
  bool is_number() const { return type_ == Type::Number; }
  bool is_string() const { return type_ == Type::String; }
  bool is_array() const { return type_ == Type::Array; }
  bool is_object() const { return type_ == Type::Object; }

  // Typed access; each throws an Error naming `what` (e.g. a file and key) on a type mismatch.
  double number(const std::string& what = "value") const;
  int64_t integer(const std::string& what = "value") const;  // must be integral
  bool boolean(const std::string& what = "value") const;
  const std::string& string(const std::string& what = "value") const;
  const std::vector<Json>& array(const std::string& what = "value") const;
  const std::map<std::string, Json>& object(const std::string& what = "value") const;

  bool has(const std::string& key) const;
  const Json& at(const std::string& key, const std::string& what = "") const;  // throws naming `what` and the key
  const Json& operator[](size_t i) const;
  size_t size() const;
  std::vector<double> numbers(const std::string& what = "value") const;  // array of numbers

 private:
  friend class JsonParser;
  Type type_ = Type::Null;
  bool bool_ = false;
  double number_ = 0;
  std::string string_;
  std::vector<Json> array_;
  std::map<std::string, Json> object_;
};

// `s` as a JSON string literal, quotes included (", \\ and control characters escaped).
std::string json_quote(const std::string& s);

}  // namespace vkpose
