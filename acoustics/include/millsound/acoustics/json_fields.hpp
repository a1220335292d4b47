#pragma once
// Reading the fields of a JSON record with a clear message when one is missing or malformed, raised as the
// reader's own error type: the one "read field or fail" of the modules that build on acoustics (acoustics'
// Eq. 6 fit files, the mill's summary.json).
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace millsound::acoustics {

/// Fields of one JSON object. Every message starts with `record` (what is read, e.g. "regression fit JSON") and
/// a missing key's ends with `expected` (what a good record is, e.g. "expected a fit written by regression_to_json").
template <class Error>
class JsonFields {
 public:
  /// Throws Error("<record>: expected an object, got <type>") when j is no object.
  JsonFields(const nlohmann::json& j, std::string record, std::string expected)
      : j_(j), record_(std::move(record)), expected_(std::move(expected)) {
    if (!j_.is_object()) fail("expected an object, got " + std::string(j_.type_name()));
  }

  [[noreturn]] void fail(const std::string& what) const { throw Error(record_ + ": " + what); }

  /// The field, or nullptr when absent.
  const nlohmann::json* find(const char* key) const {
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  /// The field; "key '<key>' is missing; <expected>" when absent.
  const nlohmann::json& required(const char* key) const {
    if (const nlohmann::json* v = find(key)) return *v;
    fail(std::string("key '") + key + "' is missing; " + expected_);
  }
  /// v as a finite number; `where` names it ("weights_j_per_pa[2]").
  double finite(const nlohmann::json& v, const std::string& where) const {
    if (!v.is_number()) fail("'" + where + "' must be a number, got " + v.dump());
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail("'" + where + "' is not finite");
    return x;
  }
  double required_number(const char* key) const { return finite(required(key), key); }
  /// Absent or null: nullopt; otherwise a number. A record built in memory may hold a non-finite one: it reads
  /// as nullopt too, as it would from the file (JSON has no inf or nan; nlohmann::json writes them as null).
  std::optional<double> optional_number(const char* key) const {
    const nlohmann::json* v = find(key);
    if (!v || v->is_null() || (v->is_number() && !std::isfinite(v->get<double>()))) return std::nullopt;
    return finite(*v, key);
  }
  /// Absent: `fallback`; otherwise true or false.
  bool flag(const char* key, bool fallback) const {
    const nlohmann::json* v = find(key);
    if (!v) return fallback;
    if (!v->is_boolean()) fail(std::string("'") + key + "' must be true or false");
    return v->get<bool>();
  }
  /// Absent: 0; otherwise a non-negative integer.
  std::size_t count(const char* key) const {
    const nlohmann::json* v = find(key);
    if (!v) return 0;
    if (!v->is_number_unsigned()) fail(std::string("'") + key + "' must be a non-negative integer");
    return v->get<std::size_t>();
  }
  /// Absent: empty; otherwise an array of finite numbers.
  std::vector<double> numbers(const char* key) const {
    std::vector<double> out;
    const nlohmann::json* v = find(key);
    if (!v) return out;
    if (!v->is_array()) fail(std::string("'") + key + "' must be an array of numbers");
    for (std::size_t i = 0; i < v->size(); ++i) out.push_back(finite((*v)[i], std::string(key) + "[" + std::to_string(i) + "]"));
    return out;
  }

 private:
  const nlohmann::json& j_;
  std::string record_, expected_;
};

}  // namespace millsound::acoustics
