// Sweeps: parse a sweep file, expand its grid into conditions, shard them and run the unfinished ones.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <sstream>
#include <thread>

#include <tbb/info.h>
#include <tbb/task_arena.h>
#include <toml++/toml.h>

#include "millsound/acoustics/atomic_file.hpp"
#include "millsound/acoustics/number_text.hpp"
#include "millsound/drum/output_size.hpp"
#include "millsound/study/json_file.hpp"
#include "millsound/study/sweep.hpp"

namespace millsound::study {
namespace fs = std::filesystem;

namespace {

std::string where(const fs::path& file, const toml::source_region& src) {
  return file.string() + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column);
}

/// Shortest text that reads back to the same double, always with a '.' or exponent so TOML keeps it a float.
std::string float_text(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eE") == std::string::npos && s.find_first_of("ni") == std::string::npos) s += ".0";
  return s;
}

/// A TOML value node as TOML value text (what an Override carries).
std::string value_text(const toml::node& n, const fs::path& file, const std::string& key) {
  if (auto v = n.as_floating_point()) {
    if (!std::isfinite(v->get()))
      throw SweepError(where(file, n.source()) + ": " + key + " = " + std::to_string(v->get()) +
                       ": not a finite number (give a finite value)");
    return float_text(v->get());
  }
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  std::ostringstream os;
  if (auto v = n.as_string()) os << *v;
  else if (auto a = n.as_array()) os << *a;
  else if (auto t = n.as_table()) os << *t;
  else throw SweepError(where(file, n.source()) + ": " + key + ": dates and times are not scene values");
  return os.str();
}

/// Flattens nested tables into dotted keys; leaves are given to `leaf(key, node)`.
template <class Leaf>
void flatten(const toml::table& t, const std::string& prefix, Leaf&& leaf) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const toml::table* sub = v.as_table();
    // a table with exactly from/to/step is a range (grid), not a nested section
    const bool range = sub && sub->size() == 3 && sub->contains("from") && sub->contains("to") && sub->contains("step");
    if (sub && !range) flatten(*sub, key, leaf);
    else leaf(key, v);
  }
}

double number(const toml::node& n, const fs::path& file, const std::string& key) {
  if (auto v = n.as_floating_point()) return v->get();
  if (auto v = n.as_integer()) return static_cast<double>(v->get());
  throw SweepError(where(file, n.source()) + ": " + key + ": expected a number");
}

std::vector<std::string> range_values(const toml::table& r, const fs::path& file, const std::string& key) {
  const double from = number(*r.get("from"), file, key + ".from");
  const double to = number(*r.get("to"), file, key + ".to");
  const double step = number(*r.get("step"), file, key + ".step");
  const bool ints = r.get("from")->is_integer() && r.get("to")->is_integer() && r.get("step")->is_integer();
  if (!(step > 0.0) || !(to >= from) || !std::isfinite(from) || !std::isfinite(to))
    throw SweepError(where(file, r.source()) + ": [grid] " + key + ": a range needs step > 0 and to >= from (got from = " +
                     std::to_string(from) + ", to = " + std::to_string(to) + ", step = " + std::to_string(step) + ")");
  // count: the tolerance 1e-9 of a step keeps `to` itself when (to - from) / step is an integer up to rounding
  const auto count = static_cast<std::size_t>(std::floor((to - from) / step + 1e-9)) + 1;
  if (count > 100000)
    throw SweepError(where(file, r.source()) + ": [grid] " + key + ": " + std::to_string(count) + " values; use a coarser step");
  std::vector<std::string> out;
  for (std::size_t k = 0; k < count; ++k) {
    const double v = from + static_cast<double>(k) * step;
    if (ints) {
      out.push_back(std::to_string(static_cast<long long>(std::llround(v))));
    } else {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.12g", v);  // 12 digits drop the k*step rounding noise (0.30000000000000004)
      out.push_back(float_text(std::strtod(buf, nullptr)));
    }
  }
  return out;
}

std::string short_value(std::string v) {
  if (v.size() > 2 && v.compare(v.size() - 2, 2, ".0") == 0) v.resize(v.size() - 2);
  if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
  return v;
}

nlohmann::json overrides_json(const std::vector<drum::Override>& o) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& x : o) j.push_back({{"key", x.key}, {"value", x.value}});
  return j;
}

fs::path error_file(const fs::path& out_dir, const std::string& name) { return out_dir / (name + ".error.txt"); }

/// The first key path at which two JSON values differ ("" if equal).
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& path) {
  if (a == b) return "";
  if (a.is_object() && b.is_object()) {
    for (const auto& [k, v] : a.items()) {
      const std::string p = path.empty() ? k : path + "." + k;
      if (!b.contains(k)) return p;
      if (auto d = first_difference(v, b.at(k), p); !d.empty()) return d;
    }
    for (const auto& [k, v] : b.items())
      if (!a.contains(k)) return path.empty() ? k : path + "." + k;
  }
  return path.empty() ? "(top level)" : path;
}

}  // namespace

std::vector<GridAxis> paper_grid() {
  GridAxis fl{"drum.fill_level", {"0.35", "0.5"}};
  GridAxis n{"drum.rpm", {}};
  for (int rpm = 30; rpm <= 75; rpm += 5) n.values.push_back(std::to_string(rpm) + ".0");
  return {fl, n};
}

Sweep load_sweep(const fs::path& file, const SceneResolver& shipped, std::optional<Protocol> protocol) {
  std::error_code ec;
  if (fs::is_directory(file, ec))
    throw SweepError(file.string() + ": is a directory, not a sweep file; give a sweep TOML such as drum/scenes/sweeps/tiny.toml "
                     "(to continue a sweep, run the same sweep file with the same --out)");
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    if (!fs::exists(file)) throw SweepError(file.string() + ": cannot open the sweep file (check the path)");
    throw SweepError(where(file, e.source()) + ": malformed TOML: " + std::string(e.description()) + " (fix the syntax there)");
  }
  Sweep s;
  s.source = file;
  s.name = file.stem().string();
  for (const auto& [k, v] : root) {
    static const char* known[] = {"scene", "name", "protocol", "share_fill", "set", "grid", "chain", "report"};
    if (std::find(std::begin(known), std::end(known), k.str()) == std::end(known))
      throw SweepError(where(file, v.source()) + ": unknown key '" + std::string(k.str()) +
                       "' (a sweep file has scene, name, protocol, share_fill, [set], [grid], [chain], [report])");
  }
  if (root.contains("protocol")) {
    const auto* p = root["protocol"].as_string();
    if (!p || (p->get() != "independent" && p->get() != "chain"))
      throw SweepError(where(file, root["protocol"].node()->source()) +
                       ": protocol: expected \"independent\" (each condition from rest, the [set] time.* keys) or \"chain\" (each from the previous condition's final state, [chain])");
    s.protocol = p->get() == "chain" ? Protocol::chain : Protocol::independent;
  }
  if (root.contains("share_fill")) {
    const auto* b = root["share_fill"].as_boolean();
    if (!b) throw SweepError(where(file, root["share_fill"].node()->source()) + ": share_fill: expected true or false");
    s.share_fill = b->get();
  }
  if (root.contains("chain")) {
    const auto* t = root["chain"].as_table();
    if (!t) throw SweepError(where(file, root["chain"].node()->source()) + ": `chain` must be a table (axis, first_spin_up_s, spin_up_s)");
    for (const auto& [k, v] : *t) {
      const std::string key(k.str());
      if (key == "axis") {
        const auto* a = v.as_string();
        if (!a) throw SweepError(where(file, v.source()) + ": [chain] axis: expected a grid key such as \"drum.rpm\"");
        s.chain.axis = a->get();
      } else if (key == "first_spin_up_s" || key == "spin_up_s") {
        const double x = number(v, file, "[chain] " + key);
        if (!(x >= 0.0) || !std::isfinite(x))
          throw SweepError(where(file, v.source()) + ": [chain] " + key + " = " + std::to_string(x) + ": expected a time >= 0 s");
        (key == "spin_up_s" ? s.chain.spin_up_s : s.chain.first_spin_up_s) = x;
      } else {
        throw SweepError(where(file, v.source()) + ": [chain] unknown key '" + key + "' (axis, first_spin_up_s, spin_up_s)");
      }
    }
  }
  if (auto n = root["name"].as_string()) s.name = n->get();
  const auto* scene = root["scene"].as_string();
  if (!scene)
    throw SweepError(file.string() + ": missing `scene = \"...\"` (a scene file relative to the sweep file, or a shipped scene name such as \"paper\")");
  const fs::path rel = file.parent_path() / scene->get();
  if (fs::exists(rel)) s.scene_file = rel;
  else if (shipped && scene->get().find('/') == std::string::npos && fs::path(scene->get()).extension().empty())
    s.scene_file = shipped(scene->get());
  else
    throw SweepError(where(file, scene->source()) + ": scene = \"" + scene->get() + "\": no such file " + rel.string() +
                     " (give a path relative to the sweep file or a shipped scene name)");

  if (auto set = root["set"].as_table())
    flatten(*set, "", [&](const std::string& key, const toml::node& v) {
      const std::string value = value_text(v, file, "[set] " + key);
      s.base_overrides.push_back({key, value, where(file, v.source()) + ": [set] " + key + " = " + value});
    });
  else if (root.contains("set"))
    throw SweepError(where(file, root["set"].node()->source()) + ": `set` must be a table of scene keys");

  if (auto grid = root["grid"].as_table()) {
    flatten(*grid, "", [&](const std::string& key, const toml::node& v) {
      GridAxis axis{key, {}};
      if (auto a = v.as_array()) {
        for (const auto& e : *a) {
          if (e.is_array() || e.is_table())
            throw SweepError(where(file, e.source()) + ": [grid] " + key + ": grid values must be scalars");
          axis.values.push_back(value_text(e, file, "[grid] " + key));
        }
      } else if (auto r = v.as_table()) {
        axis.values = range_values(*r, file, key);
      } else {
        throw SweepError(where(file, v.source()) + ": [grid] " + key +
                         ": expected a list of values or { from = a, to = b, step = c }");
      }
      if (axis.values.empty()) throw SweepError(where(file, v.source()) + ": [grid] " + key + ": empty list of values");
      s.grid.push_back(std::move(axis));
    });
    if (s.grid.empty()) throw SweepError(file.string() + ": [grid] is empty; remove it for the paper grid or list an axis");
  } else {
    s.grid = paper_grid();
  }

  if (auto rep = root["report"].as_table()) {
    for (const auto& [k, v] : *rep) {
      const std::string key(k.str());
      if (key == "sensor") {
        auto i = v.as_integer();
        if (!i || i->get() < 0) throw SweepError(where(file, v.source()) + ": [report] sensor: expected a sensor index >= 0");
        s.report.sensor = static_cast<std::size_t>(i->get());
      } else if (key == "peaks") {
        auto a = v.as_array();
        if (!a) throw SweepError(where(file, v.source()) + ": [report] peaks: expected a list such as [1, 2, 3]");
        for (const auto& e : *a) {
          auto i = e.as_integer();
          if (!i || i->get() < 1) throw SweepError(where(file, e.source()) + ": [report] peaks: 1-based peak numbers (P1 = 1)");
          s.report.peaks.push_back(static_cast<std::size_t>(i->get()));
        }
      } else if (key == "featured") {
        auto t = v.as_string();
        if (!t) throw SweepError(where(file, v.source()) + ": [report] featured: expected a condition name");
        s.report.featured = t->get();
      } else {
        throw SweepError(where(file, v.source()) + ": [report] unknown key '" + key + "' (sensor, peaks, featured)");
      }
    }
  }

  // The base scene must load; add the paper's default sensor when it has none.
  drum::Scene base = drum::load_scene(s.scene_file, s.base_overrides);
  if (base.kind == drum::SceneKind::drum && base.acoustics.enabled && base.acoustics.sensors.empty()) {
    // drum bottom: shell angle -pi/2 (scene convention, see SCENE_KEYS.md), mounted on the shell (paper Fig. 4)
    s.base_overrides.push_back({"acoustics.sensors", "[{ name = \"bottom\", theta_rad = " +
                                                         float_text(-std::numbers::pi / 2) + ", mount = \"shell\" }]"});
    base = drum::load_scene(s.scene_file, s.base_overrides);
  }
  if (base.kind != drum::SceneKind::drum)
    throw SweepError(file.string() + ": the base scene " + s.scene_file.string() + " has kind = \"" + drum::to_string(base.kind) +
                     "\"; a sweep varies drum conditions (kind = \"drum\")");
  if (protocol) s.protocol = *protocol;
  check_protocol(s, protocol ? std::string("--protocol ") + to_string(*protocol) : file.string() + ": protocol = \"chain\"");
  check_conditions(s);
  return s;
}

void check_conditions(const Sweep& s) {
  // every condition is checked before the first one runs: a bad grid value, a misspelt grid key, a time step
  // the engine refuses, an AE setting the synthesis refuses (load_scene checks what the run would meet once
  // started) or a bed that cannot be filled fails here (exit 2), not after the good conditions have run
  std::string refused;
  std::size_t bad = 0;
  const std::vector<Condition> conditions = expand(s);
  for (const Condition& c : conditions) {
    try {
      // as it will run: a chained condition with its spin-up, its beds and its start (the directory does not
      // matter here: the file a chained condition starts from is its predecessor's, not yet written)
      const drum::Scene scene = run_scene(s, c, fs::path("."));
      // a chained condition's bed is its predecessor's final state: the same scene but for the chain axis, which
      // acts after the settle (check_protocol), so the .msbed fits it; nothing of its own to fill or read
      if (!chain_predecessor(s, c))
        check_start(scene);  // the given bed read and checked, or the fill (and a pour's insertion) tried
    } catch (const drum::SceneError& e) {
      if (++bad <= 5) refused += "\n  " + c.name + ": " + e.what();
    }
  }
  if (bad > 5) refused += "\n  ... and " + std::to_string(bad - 5) + " more";
  if (bad > 0)
    throw SweepError(s.source.string() + ": " + std::to_string(bad) + " of " + std::to_string(conditions.size()) +
                     " condition(s) refused before any runs (fix the [grid] or [set] value named):" + refused);
}

std::vector<Condition> expand(const Sweep& sweep) {
  std::size_t total = 1;
  for (const auto& a : sweep.grid) total *= a.values.size();
  std::vector<Condition> out;
  out.reserve(total);
  for (std::size_t i = 0; i < total; ++i) {
    Condition c;
    c.index = i;
    std::size_t rest = i;
    for (std::size_t a = sweep.grid.size(); a-- > 0;) {  // the last axis varies fastest
      const auto& axis = sweep.grid[a];
      const std::string& value = axis.values[rest % axis.values.size()];
      c.overrides.emplace_back(axis.key, value, sweep.source.string() + ": [grid] " + axis.key + " = " + value);
      rest /= axis.values.size();
    }
    std::reverse(c.overrides.begin(), c.overrides.end());  // in axis order
    c.name = condition_name(c.overrides);
    out.push_back(std::move(c));
  }
  for (std::size_t i = 0; i < out.size(); ++i)
    for (std::size_t j = i + 1; j < out.size(); ++j)
      if (out[i].name == out[j].name)
        throw SweepError(sweep.source.string() + ": [grid] conditions " + std::to_string(i) + " and " + std::to_string(j) +
                         " both get the directory name '" + out[i].name + "' (remove the duplicate grid value)");
  return out;
}

std::string condition_name(const std::vector<drum::Override>& values) {
  std::string name;
  for (const auto& o : values) {
    if (!name.empty()) name += '_';
    const std::string v = short_value(o.value);
    if (o.key == "drum.fill_level") name += "FL" + v;
    else if (o.key == "drum.rpm") name += "N" + v + "rpm";
    else name += o.key.substr(o.key.rfind('.') + 1) + v;
  }
  for (char& ch : name)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '+' || ch == '-' || ch == '_')) ch = '-';
  return name.empty() ? "base" : name;
}

drum::Scene condition_scene(const Sweep& sweep, const Condition& condition) {
  std::vector<drum::Override> o = sweep.base_overrides;
  o.insert(o.end(), condition.overrides.begin(), condition.overrides.end());
  o.push_back({"scene.name", "\"" + sweep.name + "/" + condition.name + "\""});
  return drum::load_scene(sweep.scene_file, o);
}

void check_protocol(const Sweep& s, const std::string& origin) {
  if (s.protocol != Protocol::chain) return;
  const std::string& axis = s.chain.axis;
  if (std::none_of(s.grid.begin(), s.grid.end(), [&](const GridAxis& a) { return a.key == axis; }))
    throw SweepError(origin + ": the chain runs along [chain] axis = \"" + axis +
                     "\", which is not a [grid] axis (name one of the grid keys, or use protocol = \"independent\")");
  const auto listed = [&](const std::vector<std::string>& keys) {  // "impacts" covers "impacts.enabled"
    return std::any_of(keys.begin(), keys.end(), [&](const std::string& k) { return axis == k || axis.rfind(k + ".", 0) == 0; });
  };
  if (listed(chain_protocol_keys()) || axis == "scene.name")
    throw SweepError(origin + ": [chain] axis = \"" + axis + "\" is a key the chain sets itself for every condition (" +
                     "drum.initial_state, time.settle_s, time.steady, time.steady_s, drum.ramp_s, output.beds); chain along "
                     "another grid axis such as \"drum.rpm\", or use protocol = \"independent\"");
  if (!listed(settle_independent_keys()))
    throw SweepError(origin + ": [chain] axis = \"" + axis + "\" acts before the rotation (it changes the bed: the previous " +
                     "condition's final state would not be this condition's bed); chain along a key that acts after the settle " +
                     "(drum.rpm, time.record_s, impacts.*, acoustics.*), or use protocol = \"independent\"");
}

const char* to_string(Protocol p) { return p == Protocol::chain ? "chain" : "independent"; }

const std::vector<std::string>& chain_protocol_keys() {
  static const std::vector<std::string> keys = {"drum.initial_state", "time.settle_s", "time.steady", "time.steady_s",
                                                "drum.ramp_s", "output.beds"};
  return keys;
}

std::vector<std::vector<std::size_t>> sweep_chains(const Sweep& sweep) {
  const std::vector<Condition> all = expand(sweep);
  std::vector<std::vector<std::size_t>> chains;
  if (sweep.protocol != Protocol::chain) {
    for (const Condition& c : all) chains.push_back({c.index});
    return chains;
  }
  std::vector<std::string> keys;  // the grid values but the chain axis, as text
  for (const Condition& c : all) {
    std::string key;
    for (const auto& o : c.overrides)
      if (o.key != sweep.chain.axis) key += o.key + "=" + o.value + "\n";
    const auto it = std::find(keys.begin(), keys.end(), key);
    if (it == keys.end()) keys.push_back(key), chains.push_back({c.index});
    else chains[static_cast<std::size_t>(it - keys.begin())].push_back(c.index);  // expand() lists the axis in grid order
  }
  return chains;
}

std::optional<std::size_t> chain_predecessor(const Sweep& sweep, const Condition& condition) {
  if (sweep.protocol != Protocol::chain) return std::nullopt;
  for (const auto& chain : sweep_chains(sweep)) {
    const auto it = std::find(chain.begin(), chain.end(), condition.index);
    if (it != chain.end()) return it == chain.begin() ? std::nullopt : std::optional<std::size_t>(*(it - 1));
  }
  return std::nullopt;
}

drum::Scene run_scene(const Sweep& sweep, const Condition& condition, const fs::path& out_dir) {
  if (sweep.protocol != Protocol::chain) return condition_scene(sweep, condition);
  const drum::Scene plain = condition_scene(sweep, condition);
  const std::optional<std::size_t> previous = chain_predecessor(sweep, condition);
  std::vector<drum::Override> o = sweep.base_overrides;
  o.insert(o.end(), condition.overrides.begin(), condition.overrides.end());
  const std::string why = sweep.source.string() + ": protocol = \"chain\"";
  const bool data = plain.output.beds == drum::BedOutput::data || plain.output.beds == drum::BedOutput::both;
  o.push_back({"output.beds", data ? "\"both\"" : "\"native\"", why + " (the next condition starts from final.msbed)"});
  o.push_back({"time.steady", "\"fixed\"", why});
  if (!previous) {
    o.push_back({"time.steady_s", float_text(sweep.chain.first_spin_up_s), why + ": [chain] first_spin_up_s"});
  } else {
    const std::string prev = expand(sweep)[*previous].name;
    const fs::path bed = fs::absolute(out_dir / prev / "final.msbed").lexically_normal();
    std::string text = "\"";  // a TOML basic string
    for (char ch : bed.string()) text += (ch == '"' || ch == '\\') ? std::string("\\") + ch : std::string(1, ch);
    o.push_back({"drum.initial_state", text + "\"", why + ": the final state of " + prev});
    o.push_back({"time.settle_s", "0.0", why});
    o.push_back({"drum.ramp_s", "0.0", why});
    o.push_back({"time.steady_s", float_text(sweep.chain.spin_up_s), why + ": [chain] spin_up_s"});
  }
  o.push_back({"scene.name", "\"" + sweep.name + "/" + condition.name + "\""});
  return drum::load_scene(sweep.scene_file, o);
}

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  Shard s;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t used = 0;
    s.index = std::stoul(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("index");
    const std::string n = text.substr(slash + 1);
    s.count = std::stoul(n, &used);
    if (used != n.size()) throw std::invalid_argument("count");
  } catch (const std::exception&) {
    throw SweepError("--shard " + text + ": expected i/n with whole numbers, e.g. --shard 2/4 (shard 2 of 4)");
  }
  if (s.count < 1 || s.index < 1 || s.index > s.count)
    throw SweepError("--shard " + text + ": need 1 <= i <= n (e.g. $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT with a 1-based array)");
  return s;
}

bool in_shard(std::size_t index, const Shard& shard) { return index % shard.count == shard.index - 1; }

ConditionState condition_state(const fs::path& dir) {
  if (!fs::exists(dir)) return ConditionState::missing;
  if (fs::exists(dir / "summary.json")) {
    std::ifstream in(dir / "summary.json");
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    if (drum::is_finished_run_summary(j)) return ConditionState::finished;
  }
  if (fs::exists(dir / "checkpoint" / "state.json")) return ConditionState::interrupted;
  return ConditionState::stale;
}

ProtocolRecord protocol_record(const Sweep& sweep) {
  ProtocolRecord p;
  p.mode = sweep.protocol;
  if (p.mode == Protocol::chain) p.chain = sweep.chain, p.keys = chain_protocol_keys();
  else p.share_fill = sweep.share_fill;
  return p;
}

void to_json(nlohmann::json& j, const ProtocolRecord& p) {
  j = {{"mode", to_string(p.mode)}};
  if (p.mode == Protocol::chain)
    j.update({{"axis", p.chain.axis}, {"first_spin_up_s", p.chain.first_spin_up_s}, {"spin_up_s", p.chain.spin_up_s}, {"keys", p.keys}});
  else
    j["share_fill"] = p.share_fill;
}

void from_json(const nlohmann::json& j, ProtocolRecord& p) {
  p = ProtocolRecord{};
  const std::string mode = j.at("mode").get<std::string>();
  if (mode != "chain" && mode != "independent")
    throw std::runtime_error("protocol.mode = \"" + mode + "\": expected \"independent\" or \"chain\"");
  p.mode = mode == "chain" ? Protocol::chain : Protocol::independent;
  if (p.mode == Protocol::chain) {
    p.chain.axis = j.at("axis").get<std::string>();
    p.chain.first_spin_up_s = j.at("first_spin_up_s").get<double>();
    p.chain.spin_up_s = j.at("spin_up_s").get<double>();
    p.keys = j.at("keys").get<std::vector<std::string>>();
  } else {
    p.share_fill = j.value("share_fill", true);
  }
}

nlohmann::json sweep_to_json(const Sweep& sweep) {
  nlohmann::json j;
  j["name"] = sweep.name;
  j["source"] = sweep.source.string();
  j["scene_file"] = sweep.scene_file.string();
  j["base_overrides"] = overrides_json(sweep.base_overrides);
  nlohmann::json grid = nlohmann::json::array();
  for (const auto& a : sweep.grid) grid.push_back({{"key", a.key}, {"values", a.values}});
  j["grid"] = grid;
  nlohmann::json conds = nlohmann::json::array();
  for (const auto& c : expand(sweep)) conds.push_back({{"index", c.index}, {"name", c.name}, {"overrides", overrides_json(c.overrides)}});
  j["conditions"] = conds;
  j["report"] = {{"sensor", sweep.report.sensor}, {"peaks", sweep.report.peaks}, {"featured", sweep.report.featured}};
  j["protocol"] = protocol_record(sweep);
  return j;
}

std::optional<SweepRecord> read_sweep_record(const fs::path& dir) {
  const fs::path file = dir / "sweep.json";
  if (!fs::exists(file)) return std::nullopt;
  const nlohmann::json j = read_json_file(file);
  SweepRecord r;
  if (!j.is_object()) return r;
  r.name = j.value("name", "");
  if (j.contains("conditions"))
    for (const auto& c : j.at("conditions")) r.conditions.push_back(c.at("name").get<std::string>());
  if (j.contains("report")) {
    const nlohmann::json& rep = j.at("report");
    r.report.sensor = rep.value("sensor", std::size_t{0});
    r.report.peaks = rep.value("peaks", std::vector<std::size_t>{});
    r.report.featured = rep.value("featured", "");
  }
  if (j.contains("protocol")) {  // absent in a sweep.json from before the protocols: every condition independent
    try {
      r.protocol = j.at("protocol").get<ProtocolRecord>();
    } catch (const std::exception& e) {
      throw std::runtime_error(file.string() + ": its `protocol` record is damaged (" + e.what() +
                               "); restore it, or rerun the sweep into another --out");
    }
  }
  return r;
}

SweepResult run_sweep(const Sweep& sweep, const SweepOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  if (options.out_dir.empty()) throw SweepError("run_sweep: no output directory given (--out DIR)");
  const Runner runner = options.runner ? options.runner : default_runner();
  const std::vector<Condition> all = expand(sweep);
  const bool chained = sweep.protocol == Protocol::chain;
  const std::vector<std::vector<std::size_t>> chains = sweep_chains(sweep);
  std::vector<std::optional<std::size_t>> predecessor(all.size());
  std::vector<std::size_t> chain_of(all.size(), 0);  // a shard takes whole chains (independent: chain k is condition k)
  for (std::size_t k = 0; k < chains.size(); ++k)
    for (std::size_t l = 0; l < chains[k].size(); ++l) {
      chain_of[chains[k][l]] = k;
      if (l > 0) predecessor[chains[k][l]] = chains[k][l - 1];
    }

  // this shard's work, planned before a byte is written: one item per unfinished condition (independent) or
  // per chain with unfinished conditions (chain: a job runs the item's conditions in chain order)
  struct Item {
    std::vector<const Condition*> conditions;
    double cost = 0.0;     // balls x conditions: chains run longest first
    double memory = 0.0;   // the largest of its conditions (a chain's run one after another)
    std::string bed_key;   // shared fill: the settle_key its condition's bed is made under; "" = its own fill
  };
  // shared fills (independent protocol): one settled bed per settle_key, made by the first job that needs it
  const bool share = !chained && sweep.share_fill && (!options.runner || options.settler);
  std::vector<Item> items;
  std::vector<std::optional<drum::Scene>> scenes(all.size());  // the run scenes of the conditions to run
  std::vector<char> to_run(all.size(), 0);
  for (std::size_t k = 0; k < chains.size(); ++k) {
    if (!in_shard(k, options.shard)) continue;
    Item item;
    for (std::size_t i : chains[k]) {
      const ConditionState state = condition_state(options.out_dir / all[i].name);
      if (state == ConditionState::finished) continue;
      to_run[i] = 1;
      scenes[i] = run_scene(sweep, all[i], options.out_dir);
      item.conditions.push_back(&all[i]);
      item.memory = std::max(item.memory, drum::run_memory_bytes(*scenes[i]));
      if (share && state != ConditionState::interrupted && scenes[i]->drum.initial_state.empty() && scenes[i]->output.vtk_every == 0)
        item.bed_key = settle_key(*scenes[i]).dump();
    }
    if (item.conditions.empty()) continue;
    item.cost = static_cast<double>(drum::fill_particle_count(*scenes[item.conditions.front()->index])) *
                static_cast<double>(item.conditions.size());
    items.push_back(std::move(item));
  }
  if (chained) std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.cost > b.cost; });
  const int jobs = std::max(1, std::min<int>(options.jobs, static_cast<int>(std::max<std::size_t>(items.size(), 1))));
  std::map<std::string, std::size_t> bed_users;  // shared bed -> conditions that start from it
  for (const Item& it : items)
    if (!it.bed_key.empty()) ++bed_users[it.bed_key];
  for (Item& it : items)  // a bed nobody shares is filled by its own run, as without sharing
    if (!it.bed_key.empty() && bed_users[it.bed_key] < 2) bed_users.erase(it.bed_key), it.bed_key.clear();
  if (share) {
    // waves of `jobs` beds, their conditions interleaved: concurrent jobs settle different beds instead of
    // waiting for one, and at most 2 x jobs beds are held at once (each is freed after its last condition)
    std::vector<std::string> keys;
    std::vector<std::vector<Item>> by_bed;
    std::vector<Item> own;  // conditions that fill their own bed
    for (Item& it : items) {
      if (it.bed_key.empty()) {
        own.push_back(std::move(it));
        continue;
      }
      std::size_t b = static_cast<std::size_t>(std::find(keys.begin(), keys.end(), it.bed_key) - keys.begin());
      if (b == keys.size()) {
        keys.push_back(it.bed_key);
        by_bed.emplace_back();
      }
      by_bed[b].push_back(std::move(it));
    }
    items.clear();
    for (std::size_t wave = 0; wave < by_bed.size(); wave += static_cast<std::size_t>(jobs))
      for (std::size_t round = 0;; ++round) {
        bool any = false;
        for (std::size_t b = wave; b < std::min(by_bed.size(), wave + static_cast<std::size_t>(jobs)); ++b)
          if (round < by_bed[b].size()) items.push_back(std::move(by_bed[b][round])), any = true;
        if (!any) break;
      }
    for (Item& it : own) items.push_back(std::move(it));
  }

  {  // before a byte is written: the outputs of every condition this shard still has to run (as it will run:
     // a chained condition writes its final.msbed for the next) against the free space; the --jobs items that
     // run at once (the largest; a chain counts its largest condition) and the shared beds held meanwhile
     // against the memory limit; and the files chained conditions start from
    drum::OutputEstimate sum;
    std::size_t counted = 0;
    for (std::size_t i = 0; i < all.size(); ++i)
      if (to_run[i]) sum += drum::estimate_output(*scenes[i]), ++counted;
    std::vector<std::pair<double, std::string>> memory;  // bytes, item
    for (const Item& it : items)
      memory.emplace_back(it.memory, it.conditions.size() > 1 ? "the chain from " + it.conditions.front()->name : it.conditions.front()->name);
    std::sort(memory.begin(), memory.end(), std::greater<>());
    const std::size_t at_once = std::min<std::size_t>(memory.size(), static_cast<std::size_t>(jobs));
    double together = 0.0;
    std::string names;
    for (std::size_t k = 0; k < at_once; ++k) together += memory[k].first, names += (k ? ", " : "") + memory[k].second;
    // a shared bed is the engine's state at the end of the settle: at most what its run holds
    const std::size_t beds_held = std::min<std::size_t>(bed_users.size(), 2 * static_cast<std::size_t>(jobs));
    if (beds_held > 0) together += static_cast<double>(beds_held) * (memory.empty() ? 0.0 : memory.front().first);
    const double limit = drum::memory_limit_bytes();
    if ((at_once > 1 || beds_held > 0) && limit > 0.0 && together > limit)
      throw drum::SceneError(sweep.source.string() + ": --jobs " + std::to_string(options.jobs) + " runs " + std::to_string(at_once) +
                             (chained ? " chains" : " conditions") + " at once, and the largest (" + names + ")" +
                             (beds_held ? " with " + std::to_string(beds_held) + " shared settled bed(s)" : std::string()) + " need about " +
                             acoustics::number_text(together * 1e-9, 3) + " GB together (" +
                             acoustics::number_text(drum::kMaxBytesPerBall, 4) + " B per ball), above the limit of 80 % of this machine's memory, " +
                             acoustics::number_text(limit * 1e-9, 3) + " GB; lower --jobs" +
                             (beds_held ? " or set share_fill = false in the sweep file" : ""));
    drum::check_free_space(sum.total(), sum.parts(), options.out_dir,
                           sweep.source.string() + ": the " + std::to_string(counted) + " condition(s) to run",
                           std::string(drum::kLessOutputHint) + " (in [set]), or split the sweep with --shard across disks");
    // a chained condition to run starts from its predecessor's final.msbed: a finished predecessor must still
    // have it (a predecessor this call runs writes it; an interrupted condition resumes from its checkpoint)
    std::string lost;
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (!to_run[i] || !predecessor[i] || to_run[*predecessor[i]] ||
          condition_state(options.out_dir / all[i].name) == ConditionState::interrupted)
        continue;
      const fs::path bed = scenes[i]->drum.initial_state;
      if (!fs::exists(bed))
        lost += "\n  " + all[i].name + " starts from " + bed.string() + ", the final state of the finished " + all[*predecessor[i]].name;
    }
    if (!lost.empty())
      throw SweepError(options.out_dir.string() + ": protocol = \"chain\": the bed a condition starts from is missing:" + lost +
                       "\nRestore the file, or delete the finished condition's directory to recompute it and its final state "
                       "(finished results are never recomputed); nothing was run");
  }
  {
    std::error_code ec;
    if (fs::exists(options.out_dir, ec) && !fs::is_directory(options.out_dir, ec))
      throw SweepError(options.out_dir.string() + ": exists and is not a directory; choose another --out");
    fs::create_directories(options.out_dir, ec);
    if (ec) throw SweepError(options.out_dir.string() + ": cannot create the output directory (" + ec.message() + "); choose another --out");
  }

  // sweep.json: every shard writes the same text; a different sweep in the same directory is refused
  const nlohmann::json desc = sweep_to_json(sweep);
  const fs::path desc_file = options.out_dir / "sweep.json";
  if (fs::exists(desc_file)) {
    std::ifstream in(desc_file);
    const nlohmann::json old = nlohmann::json::parse(in, nullptr, false);
    const bool old_has_protocol = old.is_object() && old.contains("protocol");
    const auto portable = [&](nlohmann::json j) {  // paths differ between machines of one cluster job
      if (j.is_object()) j.erase("source"), j.erase("scene_file");
      // a directory written before the protocols ran every condition independently, each from its own fill
      if (j.is_object() && !old_has_protocol && sweep.protocol == Protocol::independent) j.erase("protocol");
      return j;
    };
    if (!old.is_discarded() && portable(old) != portable(desc))
      throw SweepError(options.out_dir.string() + " already holds a different sweep (sweep.json differs at '" +
                       first_difference(portable(old), portable(desc), "") +
                       "'); use another --out directory or delete the old results");
  }
  acoustics::write_text_atomically(desc_file, desc.dump(2) + "\n");

  SweepResult result;
  result.total = all.size();
  std::mutex mu;
  std::size_t settled = 0;
  std::vector<char> broken(all.size(), 0);  // failed (or not run) in this call: a chained successor cannot start
  const auto emit = [&](SweepEvent e) {  // caller holds mu
    e.done = settled;
    e.total = result.assigned;
    if (options.on_event) options.on_event(e);
  };
  const auto fail = [&](const Condition& c, const std::string& msg, double wall, bool numerical = false) {  // caller holds mu
    ++settled;
    broken[c.index] = 1;
    result.failed.push_back({c.name, msg, numerical});
    try {
      acoustics::write_text_atomically(error_file(options.out_dir, c.name), c.name + ": " + msg + "\n");
    } catch (const std::exception&) {
      // the failure is still reported through the result and the event
    }
    emit({SweepEvent::Kind::failed, &c, 0, 0, wall, msg, nullptr});
  };

  for (const auto& c : all) {
    if (!in_shard(chain_of[c.index], options.shard)) continue;
    ++result.assigned;
    if (to_run[c.index]) continue;
    // finished: never recomputed, but it must be the result of this condition's scene (where the sweep
    // directory is mounted, and so the path of the bed a chained condition started from, does not count)
    const fs::path dir = options.out_dir / c.name;
    std::string stale;
    try {
      const auto have = read_json_file(dir / "summary.json").get<drum::RunSummary>();
      if (have.scene) {
        drum::RunSummary want;
        want.scene = run_scene(sweep, c, options.out_dir);
        const std::vector<std::string> moved = chained ? std::vector<std::string>{"drum.initial_state"} : std::vector<std::string>{};
        if (auto d = first_difference(drum::scene_record_without(have, moved), drum::scene_record_without(want, moved), "scene"); !d.empty())
          stale = "finished result in " + dir.string() + " was made with a different scene (" + d +
                  "); delete that directory to recompute it, or use another --out";
      }
    } catch (const std::exception& e) {
      stale = e.what();
    }
    std::lock_guard lock(mu);
    if (!stale.empty()) {
      fail(c, stale, 0.0);
      continue;
    }
    ++result.skipped;
    ++settled;
    std::error_code ec;
    fs::remove(error_file(options.out_dir, c.name), ec);
    emit({SweepEvent::Kind::skipped, &c, 0, 0, 0.0, "", nullptr});
  }

  const int total_threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  const int per_job = std::max(1, total_threads / jobs);
  std::atomic<std::size_t> next{0};

  std::function<SettledBed(const drum::Scene&, const RunOptions&)> settler = options.settler;
  if (!settler) settler = [](const drum::Scene& sc, const RunOptions& o) { return millsound::settle(sc, o); };
  struct BedSlot {
    enum class State { empty, settling, ready, failed } state = State::empty;
    SettledBed bed;
    std::string error;
    bool numerical = false, stopped = false;
    std::size_t users_left = 0;  // conditions still to take it; the bed is freed at 0
  };
  std::map<std::string, BedSlot> beds;
  for (const auto& [key, n] : bed_users) beds[key].users_left = n;
  std::condition_variable bed_ready;

  enum class Outcome { finished, failed, interrupted };
  // runs one condition (from its shared bed when bed_key is set); the caller does not hold mu
  const auto run_condition = [&](const Condition& c, const std::string& bed_key, tbb::task_arena& arena) -> Outcome {
    const fs::path dir = options.out_dir / c.name;
    const auto tc = Clock::now();
    {
      std::lock_guard lock(mu);
      emit({SweepEvent::Kind::started, &c, 0, 0, since(t0), "", nullptr});
    }
    BedSlot* slot = bed_key.empty() ? nullptr : &beds.at(bed_key);  // std::map nodes stay put
    const auto release = [&] {  // the condition is done with its shared bed; the last one frees it
      if (!slot) return;
      std::lock_guard lock(mu);
      if (--slot->users_left == 0) slot->bed = SettledBed{};
      slot = nullptr;
    };
    try {
      const drum::Scene& scene = *scenes[c.index];
      RunRequest req;
      req.scene = &scene;
      req.out_dir = dir;
      req.threads = per_job;
      req.stop = options.stop;
      if (options.on_progress)
        req.on_progress = [&](const Progress& p) {
          std::lock_guard lock(mu);
          options.on_progress(c, p);
        };
      switch (condition_state(dir)) {
        case ConditionState::interrupted: req.resume = true; break;
        case ConditionState::stale: fs::remove_all(dir); break;
        default: break;
      }
      if (slot) {
        std::unique_lock lock(mu);
        const bool mine = slot->state == BedSlot::State::empty;
        if (mine) {
          slot->state = BedSlot::State::settling;
          lock.unlock();
          RunOptions ro;
          ro.threads = per_job;
          ro.stop = options.stop;
          ro.on_progress = req.on_progress;
          SettledBed bed;
          std::string error;
          bool numerical = false, stopped = false;
          try {
            arena.execute([&] { bed = settler(scene, ro); });
          } catch (const drum::FillStopped& e) {
            stopped = true, error = e.what();
          } catch (const NumericalFailure& e) {
            numerical = true, error = e.what();
          } catch (const std::exception& e) {
            error = e.what();
          }
          lock.lock();
          slot->bed = std::move(bed);
          slot->error = error, slot->numerical = numerical, slot->stopped = stopped;
          slot->state = error.empty() ? BedSlot::State::ready : BedSlot::State::failed;
          bed_ready.notify_all();
        }
        bed_ready.wait(lock, [&] { return slot->state != BedSlot::State::settling; });
        if (slot->state == BedSlot::State::failed) {
          const std::string error = slot->error;
          const bool stopped = slot->stopped, numerical = slot->numerical;
          lock.unlock();
          release();
          std::lock_guard relock(mu);
          if (stopped) {
            ++result.interrupted;
            emit({SweepEvent::Kind::interrupted, &c, 0, 0, since(tc), error, nullptr});
            return Outcome::interrupted;
          }
          fail(c, "its shared fill and settle failed: " + error, since(tc), numerical);
          return Outcome::failed;
        }
        req.bed = &slot->bed;                // read-only while users are left
        req.charge_settle_wall = mine;       // the fill and settle are charged once, to the condition that made them
      }
      nlohmann::json written;
      arena.execute([&] { written = runner(req); });
      release();
      const auto summary = written.get<drum::RunSummary>();  // a runner's result that is no drum summary fails the condition
      std::lock_guard lock(mu);
      ++result.ran;
      ++settled;
      std::error_code ec;
      fs::remove(error_file(options.out_dir, c.name), ec);
      emit({SweepEvent::Kind::finished, &c, 0, 0, since(tc), "", &summary});
      return Outcome::finished;
    } catch (const Interrupted& e) {
      release();
      std::lock_guard lock(mu);
      ++result.interrupted;
      emit({SweepEvent::Kind::interrupted, &c, 0, 0, since(tc), e.what(), nullptr});
    } catch (const drum::FillStopped& e) {  // stopped in its fill: nothing to resume, the rerun starts it afresh
      release();
      std::lock_guard lock(mu);
      ++result.interrupted;
      emit({SweepEvent::Kind::interrupted, &c, 0, 0, since(tc), e.what(), nullptr});
    } catch (const NumericalFailure& e) {
      release();
      std::lock_guard lock(mu);
      fail(c, e.what(), since(tc), true);
      return Outcome::failed;
    } catch (const std::exception& e) {
      release();
      std::lock_guard lock(mu);
      fail(c, e.what(), since(tc));
      return Outcome::failed;
    }
    return Outcome::interrupted;
  };

  const auto work = [&] {
    tbb::task_arena arena(per_job);
    for (;;) {
      if (options.stop && options.stop->load()) return;
      const std::size_t k = next.fetch_add(1);
      if (k >= items.size()) return;
      for (const Condition* c : items[k].conditions) {  // a chain in order; one condition otherwise
        if (options.stop && options.stop->load()) return;
        if (const auto p = predecessor[c->index]; p && broken[*p]) {  // it would start from a final state never written
          std::lock_guard lock(mu);
          fail(*c, "not run: " + all[*p].name + ", whose final state it starts from, failed or was not run", 0.0);
          continue;
        }
        if (run_condition(*c, items[k].bed_key, arena) == Outcome::interrupted) break;  // the rerun continues the chain here
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 1; j < jobs; ++j) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  result.wall_s = since(t0);
  return result;
}

}  // namespace millsound::study
