// Scene parsing and validation: one schema table (below) drives parsing, range checks, the resolved-key dump
// (summary.json "scene"), the resolved TOML (checkpoints) and the key reference drum/SCENE_KEYS.md.
#include "millsound/drum/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <variant>

#include <unistd.h>

#include <toml++/toml.h>

#include "adapters.hpp"
#include "env_number.hpp"
#include "fill.hpp"
#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/number_text.hpp"
#include "millsound/acoustics/synthesis.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/suggest.hpp"
#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/time_step.hpp"

namespace millsound::drum {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Kind { Float, Int, Bool, String, FloatArray };

/// Allowed interval of a numeric key; open ends exclude the bound.
struct Range {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
};
Range closed(double lo, double hi) { return {lo, hi, false, false}; }
Range positive(double hi = kInf) { return {0.0, hi, true, false}; }
Range nonneg(double hi = kInf) { return {0.0, hi, false, false}; }
Range open_range(double lo, double hi) { return {lo, hi, true, true}; }

/// An enum key: its scene-file names (to_string of each value, in the order given) and where it is stored.
template <class G>
struct Choice {
  std::vector<std::string> names;
  std::function<std::size_t(const G&)> get;     ///< index of the stored value in names
  std::function<void(G&, std::size_t)> set;     ///< stores the value names[i] names
};

template <class G, class E>
Choice<G> choice(E G::*member, std::initializer_list<E> values) {
  const std::vector<E> v(values);
  Choice<G> c;
  for (E e : v) c.names.emplace_back(to_string(e));
  c.get = [member, v](const G& g) { return static_cast<std::size_t>(std::find(v.begin(), v.end(), g.*member) - v.begin()); };
  c.set = [member, v](G& g, std::size_t i) { g.*member = v[i]; };
  return c;
}

template <class G>
using Member = std::variant<double G::*, int G::*, std::int64_t G::*, std::uint64_t G::*, bool G::*,
                            std::string G::*, std::vector<double> G::*, std::optional<double> G::*, Choice<G>>;

/// One scene key: its name inside its section, unit, allowed values, meaning and where it is stored.
template <class G>
struct Field {
  const char* key;
  Member<G> member;
  const char* unit;
  Range range;
  std::vector<std::string> choices;  ///< allowed strings (empty: any)
  const char* meaning;
  const char* default_note = nullptr;  ///< documented default when it is derived, not a constant
};

template <class G>
Kind field_kind(const Member<G>& m) {
  switch (m.index()) {
    case 0: return Kind::Float;
    case 1: case 2: case 3: return Kind::Int;
    case 4: return Kind::Bool;
    case 5: return Kind::String;
    case 6: return Kind::FloatArray;
    case 7: return Kind::Float;  // optional<double>: 0 = unset
    default: return Kind::String;  // Choice: one of its names
  }
}

std::string fmt_double(double v) { return acoustics::number_text(v, 15); }

std::string range_text(const std::string& key, const Range& r) {
  std::string s;
  if (std::isfinite(r.lo)) s += fmt_double(r.lo) + (r.lo_open ? " < " : " ≤ ");
  s += key;
  if (std::isfinite(r.hi)) s += (r.hi_open ? " < " : " ≤ ") + fmt_double(r.hi);
  return s;
}

bool in_range(double v, const Range& r) {
  if (!std::isfinite(v)) return false;
  if (r.lo_open ? !(v > r.lo) : !(v >= r.lo)) return false;
  if (r.hi_open ? !(v < r.hi) : !(v <= r.hi)) return false;
  return true;
}

/// Where messages point: the file (line:column) or the --set override that gave a key.
struct Context {
  std::string origin;
  std::map<std::string, std::string> overrides;  ///< full key -> where it was given ("command line '--set k=v'")

  std::string where(const toml::node& node, const std::string& full_key) const {
    if (const std::string* text = override_of(full_key)) return *text;
    const auto& src = node.source();
    std::string s = origin;
    if (src.begin.line > 0) s += ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column);
    return s;
  }
  /// For a check across keys (no one node): the --set that gave the key, else the file.
  std::string where(const std::string& full_key) const {
    if (const std::string* text = override_of(full_key)) return *text;
    return origin;
  }

 private:
  const std::string* override_of(const std::string& full_key) const {
    for (const auto& [k, text] : overrides)
      if (full_key == k || full_key.rfind(k + ".", 0) == 0 || full_key.rfind(k + "[", 0) == 0) return &text;
    return nullptr;
  }
};

/// "a, b, c" -> {"a", "b", "c"} (the schema's key lists, for the did-you-mean of an unknown key).
std::vector<std::string> split_list(const std::string& list) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < list.size()) {
    const std::size_t comma = list.find(", ", start);
    out.push_back(list.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 2;
  }
  return out;
}

[[noreturn]] void fail(const Context& ctx, const toml::node& node, const std::string& full_key, const std::string& what) {
  throw SceneError(ctx.where(node, full_key) + ": " + full_key + ": " + what);
}

const char* type_name(Kind k) {
  switch (k) {
    case Kind::Float: return "a number";
    case Kind::Int: return "an integer";
    case Kind::Bool: return "true or false";
    case Kind::String: return "a string";
    case Kind::FloatArray: return "an array of numbers";
  }
  return "?";
}

std::string node_text(const toml::node& n) {
  std::ostringstream os;
  n.visit([&](const auto& v) {
    if constexpr (toml::is_table<decltype(v)>) os << "{table}";
    else if constexpr (toml::is_array<decltype(v)>) os << "[array]";
    else os << v;
  });
  return os.str();
}

std::string choices_text(const std::vector<std::string>& c) {
  std::string s;
  for (std::size_t i = 0; i < c.size(); ++i) s += (i ? " | " : "") + ("\"" + c[i] + "\"");
  return s;
}

/// Escapes the table separator for Markdown cells.
std::string md_escape(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

/// Reads one key into its member with type and range checks.
template <class G>
void read_field(const Field<G>& f, G& obj, const toml::node& node, const std::string& full, const Context& ctx) {
  const Kind kind = field_kind(f.member);
  auto bad_type = [&] {
    fail(ctx, node, full, "expected " + std::string(type_name(kind)) + ", got " + node_text(node) +
                              (f.range.lo > -kInf || f.range.hi < kInf ? " (allowed: " + range_text(f.key, f.range) + ")" : ""));
  };
  auto check_range = [&](double v) {
    if (!in_range(v, f.range))
      fail(ctx, node, full, "value " + fmt_double(v) + " is out of range; allowed " + range_text(f.key, f.range) +
                                (f.unit[0] ? std::string(" [") + f.unit + "]" : "") + " — " + f.meaning);
  };
  auto number = [&](const toml::node& n, double& out) {
    if (auto d = n.as_floating_point()) out = d->get();
    else if (auto i = n.as_integer()) out = static_cast<double>(i->get());
    else return false;
    return true;
  };
  std::visit(
      [&](const auto& m) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(m)>, Choice<G>>) {
          auto str = node.as_string();
          if (!str) bad_type();
          const std::string v = str->get();
          const auto it = std::find(m.names.begin(), m.names.end(), v);
          if (it == m.names.end()) fail(ctx, node, full, "\"" + v + "\" is not allowed; use one of " + choices_text(m.names));
          m.set(obj, static_cast<std::size_t>(it - m.names.begin()));
          return;
        } else {
        using T = std::remove_reference_t<decltype(obj.*m)>;
        if constexpr (std::is_same_v<T, double>) {
          double v;
          if (!number(node, v)) bad_type();
          check_range(v);
          obj.*m = v;
        } else if constexpr (std::is_same_v<T, std::optional<double>>) {
          double v;
          if (!number(node, v)) bad_type();
          check_range(v);
          obj.*m = v != 0.0 ? std::optional<double>(v) : std::nullopt;  // 0 = not given
        } else if constexpr (std::is_same_v<T, bool>) {
          auto b = node.as_boolean();
          if (!b) bad_type();
          obj.*m = b->get();
        } else if constexpr (std::is_same_v<T, std::string>) {
          auto s = node.as_string();
          if (!s) bad_type();
          const std::string v = s->get();
          if (!f.choices.empty() && std::find(f.choices.begin(), f.choices.end(), v) == f.choices.end())
            fail(ctx, node, full, "\"" + v + "\" is not allowed; use one of " + choices_text(f.choices));
          obj.*m = v;
        } else if constexpr (std::is_same_v<T, std::vector<double>>) {
          auto a = node.as_array();
          if (!a) bad_type();
          std::vector<double> v;
          for (const auto& e : *a) {
            double x;
            if (!number(e, x)) fail(ctx, e, full, "expected an array of numbers, got element " + node_text(e));
            if (!in_range(x, f.range))
              fail(ctx, e, full, "element " + fmt_double(x) + " is out of range; allowed " + range_text(f.key, f.range));
            v.push_back(x);
          }
          obj.*m = std::move(v);
        } else {
          auto i = node.as_integer();
          if (!i) bad_type();
          const auto v = i->get();
          check_range(static_cast<double>(v));
          obj.*m = static_cast<T>(v);
        }
        }
      },
      f.member);
}

template <class G>
void emit_field(const Field<G>& f, const G& obj, toml::table& t) {
  std::visit(
      [&](const auto& m) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(m)>, Choice<G>>) {
          t.insert_or_assign(f.key, m.names[m.get(obj)]);
          return;
        } else {
        using T = std::remove_cvref_t<decltype(obj.*m)>;
        if constexpr (std::is_same_v<T, std::vector<double>>) {
          toml::array a;
          for (double x : obj.*m) a.push_back(x);
          t.insert_or_assign(f.key, std::move(a));
        } else if constexpr (std::is_same_v<T, std::optional<double>>) {
          t.insert_or_assign(f.key, (obj.*m).value_or(0.0));
        } else if constexpr (std::is_same_v<T, std::uint64_t> || std::is_same_v<T, int>) {
          t.insert_or_assign(f.key, static_cast<std::int64_t>(obj.*m));
        } else {
          t.insert_or_assign(f.key, obj.*m);
        }
        }
      },
      f.member);
}

/// Enum keys list their names as the allowed choices (for the error messages and SCENE_KEYS.md).
template <class G>
std::vector<Field<G>> with_choices(std::vector<Field<G>> fields) {
  for (auto& f : fields)
    if (const auto* c = std::get_if<Choice<G>>(&f.member)) f.choices = c->names;
  return fields;
}

template <class G>
std::string default_text(const Field<G>& f, const G& obj) {
  if (f.default_note) return f.default_note;
  toml::table t;
  emit_field(f, obj, t);
  const toml::node& n = *t.get(f.key);
  std::ostringstream os;
  if (auto str = n.as_string()) os << "\"" << str->get() << "\"";
  else if (auto d = n.as_floating_point()) os << fmt_double(d->get());
  else if (auto a = n.as_array()) os << (a->empty() ? "[]" : "[…]");
  else if (auto i = n.as_integer()) os << i->get();
  else if (auto b = n.as_boolean()) os << (b->get() ? "true" : "false");
  return os.str();
}

/// One section (or array-of-tables section) of the schema, type-erased over its struct.
struct Section {
  virtual ~Section() = default;
  virtual const std::string& path() const = 0;      ///< e.g. "drum.lifters"
  virtual bool is_array() const = 0;                ///< array of tables, e.g. acoustics.sensors
  virtual bool knows(const std::string& key) const = 0;
  virtual std::string key_list() const = 0;
  /// Reads the section's keys from `t` (the section's table, or one array element). Records given keys.
  virtual void read(Scene& s, const toml::table& t, const std::string& prefix, const Context& ctx,
                    std::vector<std::string>& given) const = 0;
  virtual void read_array(Scene& s, const toml::array& a, const Context& ctx) const = 0;
  virtual void emit(const Scene& s, toml::table& t) const = 0;
  virtual void doc(std::ostream& os) const = 0;
};

template <class G>
struct Group final : Section {
  std::string path_;
  G& (*get)(Scene&);
  std::vector<Field<G>> fields;
  Group(std::string p, G& (*g)(Scene&), std::vector<Field<G>> f) : path_(std::move(p)), get(g), fields(with_choices(std::move(f))) {}
  const std::string& path() const override { return path_; }
  bool is_array() const override { return false; }
  bool knows(const std::string& key) const override {
    return std::any_of(fields.begin(), fields.end(), [&](const Field<G>& f) { return key == f.key; });
  }
  std::string key_list() const override {
    std::string s;
    for (const auto& f : fields) s += (s.empty() ? "" : ", ") + std::string(f.key);
    return s;
  }
  void read(Scene& s, const toml::table& t, const std::string& prefix, const Context& ctx,
            std::vector<std::string>& given) const override {
    G& obj = get(s);
    for (const auto& f : fields)
      if (const toml::node* n = t.get(f.key)) {
        read_field(f, obj, *n, prefix + "." + f.key, ctx);
        given.push_back(prefix + "." + f.key);
      }
  }
  void read_array(Scene&, const toml::array&, const Context&) const override {}
  void emit(const Scene& s, toml::table& t) const override {
    const G& obj = get(const_cast<Scene&>(s));
    for (const auto& f : fields) emit_field(f, obj, t);
  }
  void doc(std::ostream& os) const override {
    Scene defaults;
    const G& obj = get(defaults);
    for (const auto& f : fields) {
      std::string allowed = f.choices.empty() ? "" : md_escape(choices_text(f.choices));
      if (f.range.lo > -kInf || f.range.hi < kInf) allowed = range_text(f.key, f.range);
      std::string def = default_text(f, obj);
      os << "| `" << path_ << "." << f.key << "` | " << (f.unit[0] ? f.unit : "—") << " | `" << def << "` | "
         << (allowed.empty() ? "any" : allowed) << " | " << f.meaning << " |\n";
    }
  }
};

template <class E>
struct ArrayGroup final : Section {
  std::string path_;
  std::vector<E>& (*get)(Scene&);
  std::vector<Field<E>> fields;
  const char* default_note;
  ArrayGroup(std::string p, std::vector<E>& (*g)(Scene&), std::vector<Field<E>> f, const char* note)
      : path_(std::move(p)), get(g), fields(with_choices(std::move(f))), default_note(note) {}
  const std::string& path() const override { return path_; }
  bool is_array() const override { return true; }
  bool knows(const std::string& key) const override {
    return std::any_of(fields.begin(), fields.end(), [&](const Field<E>& f) { return key == f.key; });
  }
  std::string key_list() const override {
    std::string s;
    for (const auto& f : fields) s += (s.empty() ? "" : ", ") + std::string(f.key);
    return s;
  }
  void read(Scene&, const toml::table&, const std::string&, const Context&, std::vector<std::string>&) const override {}
  void read_array(Scene& s, const toml::array& a, const Context& ctx) const override {
    std::vector<E> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string prefix = path_ + "[" + std::to_string(i) + "]";
      const toml::table* t = a[i].as_table();
      if (!t) fail(ctx, a[i], prefix, "expected a table like { " + key_list() + " }");
      E e{};
      for (const auto& [k, v] : *t)
        if (!knows(std::string(k.str())))
          fail(ctx, v, prefix + "." + std::string(k.str()),
               "unknown key" + did_you_mean(std::string(k.str()), split_list(key_list()), prefix + ".") + "; allowed keys here: " + key_list());
      for (const auto& f : fields)
        if (const toml::node* n = t->get(f.key)) read_field(f, e, *n, prefix + "." + f.key, ctx);
      out.push_back(std::move(e));
    }
    get(s) = std::move(out);
  }
  void emit(const Scene& s, toml::table& t) const override {
    toml::array arr;
    for (const E& e : get(const_cast<Scene&>(s))) {
      toml::table et;
      for (const auto& f : fields) emit_field(f, e, et);
      arr.push_back(std::move(et));
    }
    // parent table gets the array under the last path component
    t.insert_or_assign(path_.substr(path_.rfind('.') + 1), std::move(arr));
  }
  void doc(std::ostream& os) const override {
    os << "| `" << path_ << "` | — | " << default_note << " | array of tables | one entry per item; keys below |\n";
    static const E defaults{};
    for (const auto& f : fields) {
      std::string allowed = f.choices.empty() ? "" : md_escape(choices_text(f.choices));
      if (f.range.lo > -kInf || f.range.hi < kInf) allowed = range_text(f.key, f.range);
      os << "| `" << path_ << "[]."  << f.key << "` | " << (f.unit[0] ? f.unit : "—") << " | `"
         << default_text(f, defaults) << "` | " << (allowed.empty() ? "any" : allowed) << " | " << f.meaning << " |\n";
    }
  }
};

std::vector<Field<Material>> material_fields(bool wall) {
  const char* inherit_e = wall ? "= particles.youngs_modulus_pa" : nullptr;
  const char* inherit_nu = wall ? "= particles.poisson_ratio" : nullptr;
  const char* inherit_e_r = wall ? "= particles.restitution" : nullptr;
  const char* inherit_mu = wall ? "= particles.friction" : nullptr;
  const char* inherit_mur = wall ? "= particles.rolling_friction" : nullptr;
  const char* inherit_cn = wall ? "= particles.normal_damping_coefficient" : nullptr;
  std::vector<Field<Material>> fields = {
      {"youngs_modulus_pa", &Material::youngs_modulus_pa, "Pa", positive(), {}, "Young's modulus E (Hertz normal stiffness, Table 2)", inherit_e},
      {"poisson_ratio", &Material::poisson_ratio, "", {kernels::kMinPoissonRatio, kernels::kMaxPoissonRatio, false, true}, {}, "Poisson ratio ν", inherit_nu},
      {"restitution", &Material::restitution, "", {kernels::kMinRestitution, kernels::kMaxRestitution, true, false}, {}, "normal coefficient of restitution e; sets the normal damping (Tsuji/LIGGGHTS form) unless normal_damping_coefficient > 0", inherit_e_r},
      {"friction", &Material::friction, "", nonneg(10.0), {}, "sliding friction coefficient μ (Coulomb limit μ|F_n|)", inherit_mu},
      {"rolling_friction", &Material::rolling_friction, "", nonneg(1.0), {}, "rolling friction coefficient μ_r (torque −μ_r R|F_n| ω̂, Eq. 5)", inherit_mur},
      {"normal_damping_coefficient", &Material::normal_damping_coefficient, "N·s/m", nonneg(), {},
       "raw viscous normal damping c_n (F_d = −c_n v_n); paper Table 2 lists 1e-6, read as c_n in N·s/m that is a practically elastic contact (e > 0.9999 for a 12.7 mm steel ball); 0 = damping from `restitution`", inherit_cn},
  };
  // the balls' density is a [particles] key; the wall takes it (resolve)
  if (!wall) fields.insert(fields.begin(), {"density_kg_m3", &Material::density_kg_m3, "kg/m³", positive(1e5), {}, "ball density ρ (Table 2: 7800)"});
  return fields;
}

using acoustics::AmplitudeLaw;
using acoustics::SensorMount;
using acoustics::SpectrumWindow;
using acoustics::SynthesisMethod;

const std::vector<std::unique_ptr<Section>>& schema() {
  static const std::vector<std::unique_ptr<Section>> s = [] {
    std::vector<std::unique_ptr<Section>> v;
    v.push_back(std::make_unique<Group<Scene>>("scene", [](Scene& s) -> Scene& { return s; }, std::vector<Field<Scene>>{
        {"kind", choice(&Scene::kind, {SceneKind::drum, SceneKind::plate_impact, SceneKind::sphere_collision}), "", {}, {}, "what to simulate: the rotating drum (section 3), one ball hitting a plate (section 2.2, and the sphere–plane benchmarks of Chung & Ooi 2011), or two balls colliding ([collision])"},
        {"seed", &Scene::seed, "", nonneg(9.007199254740992e15), {}, "random seed of the filling (same seed, same result, any thread count)"},
        {"name", &Scene::name, "", {}, {}, "name of the run in summaries", "file stem"},
        {"gravity_m_s2", &Scene::gravity_m_s2, "m/s²", closed(-1e4, 1e4), {}, "gravity vector [g_x, g_y, g_z]; a drum scene's must point along −y (the bed rests at the bottom of the shell, x–y is its cross-section), the single-contact scenes take any (Chung & Ooi: [0, 0, 0])", "[0, −9.81, 0]"},
    }));
    v.push_back(std::make_unique<Group<ParticleSpec>>("particles", [](Scene& s) -> ParticleSpec& { return s.particles; }, std::vector<Field<ParticleSpec>>{
        {"diameter_m", &ParticleSpec::diameter_m, "m", positive(1.0), {}, "ball diameter d (mono-sized; Table 2: 12.7 mm)"},
    }));
    v.push_back(std::make_unique<Group<Material>>("particles", [](Scene& s) -> Material& { return s.particles.material; }, material_fields(false)));
    v.push_back(std::make_unique<Group<SizeDistribution>>("particles.size_distribution", [](Scene& s) -> SizeDistribution& { return s.particles.size_distribution; }, std::vector<Field<SizeDistribution>>{
        {"diameters_m", &SizeDistribution::diameters_m, "m", positive(1.0), {}, "diameters of the size classes; empty = mono-sized at particles.diameter_m"},
        {"fractions", &SizeDistribution::fractions, "", positive(), {}, "fraction of each class (normalised to sum 1)"},
        {"basis", choice(&SizeDistribution::basis, {SizeBasis::number, SizeBasis::mass}), "", {}, {}, "whether fractions count particles or mass"},
    }));
    v.push_back(std::make_unique<Group<Material>>("wall", [](Scene& s) -> Material& { return s.wall; }, material_fields(true)));
    v.push_back(std::make_unique<Group<DrumSpec>>("drum", [](Scene& s) -> DrumSpec& { return s.drum; }, std::vector<Field<DrumSpec>>{
        {"diameter_m", &DrumSpec::diameter_m, "m", positive(100.0), {}, "inner shell diameter D (Table 2: 635 mm)"},
        {"length_m", &DrumSpec::length_m, "m", positive(100.0), {}, "periodic axial length L (no end walls)", "4 × particles.diameter_m"},
        {"fill_level", &DrumSpec::fill_level, "", open_range(0.0, 0.9), {}, "filling level FL: fraction of the drum cross-section occupied by the bed, voids included"},
        {"rpm", &DrumSpec::rpm, "1/min", nonneg(1000.0), {}, "rotation speed N about +z (counter-clockwise seen from +z)"},
        {"ramp_s", &DrumSpec::ramp_s, "s", nonneg(100.0), {}, "linear spin-up time from rest to rpm"},
        {"particle_count", &DrumSpec::particle_count, "", closed(0, 1000000000), {}, "0 = the count that fills fill_level (see above); > 0 = exactly this many balls, the lowest of the packed surplus (to run the very scene of a peer code, e.g. the LIGGGHTS anchor's 3150)"},
        {"fill", choice(&DrumSpec::fill, {FillMethod::compact, FillMethod::pour}), "", {}, {}, "how the bed is made (see **Beds** above): `compact` = lattice surplus packed strongly damped and cut to fill_level; `pour` = the peers' pour, random non-overlapping insertion from the bottom up with the scene's own contacts until at rest, drum.particle_count (or the nominal count at φ = 0.6) balls"},
        {"initial_state", &DrumSpec::initial_state, "", {}, {}, "start from this bed instead of a fill (see **Beds** above): a LAMMPS/LIGGGHTS data file or text dump, a millsound .vtp snapshot or .msbed bed; relative to the scene file (to the working directory when given with --set); \"\" = fill"},
    }));
    v.push_back(std::make_unique<Group<Lifters>>("drum.lifters", [](Scene& s) -> Lifters& { return s.drum.lifters; }, std::vector<Field<Lifters>>{
        {"count", &Lifters::count, "", closed(0, 360), {}, "number of lifter bars, evenly spaced; 0 = smooth shell"},
        {"height_m", &Lifters::height_m, "m", nonneg(10.0), {}, "radial height of a lifter bar"},
        {"width_m", &Lifters::width_m, "m", nonneg(10.0), {}, "tangential width of a lifter bar"},
    }));
    v.push_back(std::make_unique<Group<TimeSpec>>("time", [](Scene& s) -> TimeSpec& { return s.time; }, std::vector<Field<TimeSpec>>{
        {"dt_s", &TimeSpec::dt_s, "s", positive(1e-2), {}, "DEM time step", "dt_rayleigh_fraction × Rayleigh time"},
        {"dt_rayleigh_fraction", &TimeSpec::dt_rayleigh_fraction, "", open_range(0.0, 1.0), {}, "time step as a fraction of the Rayleigh time of the smallest ball (used when dt_s is not given)"},
        {"skin_m", &TimeSpec::skin_m, "m", positive(1.0), {}, "neighbour-list skin (list cutoff = r_i + r_j + skin; rebuilt after a move of skin/2)", "2 mm × d_max / 12.7 mm"},
        {"settle_s", &TimeSpec::settle_s, "s", nonneg(100.0), {}, "settling time of the filled bed in the still drum"},
        {"steady", choice(&TimeSpec::steady, {SteadyMode::automatic, SteadyMode::fixed}), "", {}, {}, "steady state: `auto` = after the ramp, the means of KE and power draw over two consecutive windows of steady_window_s differ by less than steady_tolerance (relative) or by less than the fluctuation of the samples within the windows (pooled standard deviation: no trend stands out of the noise); `fixed` = after steady_s of rotation (paper: 4 s)"},
        {"steady_s", &TimeSpec::steady_s, "s", nonneg(1000.0), {}, "fixed: rotation time before recording (paper: 4 s); unused by auto"},
        {"steady_tolerance", &TimeSpec::steady_tolerance, "", open_range(0.0, 1.0), {}, "auto: allowed relative change of the window means of KE and power between consecutive windows"},
        {"steady_window_s", &TimeSpec::steady_window_s, "s", positive(100.0), {}, "auto: length of each averaging window"},
        {"record_s", &TimeSpec::record_s, "s", nonneg(1000.0), {}, "recording window after the steady state (paper: 0.2 s)"},
        {"max_s", &TimeSpec::max_s, "s", positive(1e5), {}, "auto: rotation time after which a run without steady state stops with an error"},
    }));
    v.push_back(std::make_unique<Group<ImpactSpec>>("impacts", [](Scene& s) -> ImpactSpec& { return s.impacts; }, std::vector<Field<ImpactSpec>>{
        {"enabled", &ImpactSpec::enabled, "", {}, {}, "record particle–wall impacts in the recording window (off: no recording cost at all)"},
        {"min_normal_velocity_mps", &ImpactSpec::min_normal_velocity_mps, "m/s", nonneg(100.0), {},
         "an onset of a new particle–wall contact is a counted impact when its normal approach speed v_n reaches this; 0.1 m/s (free fall from 0.5 mm, E = 4.2e-5 J for a 12.7 mm steel ball) is 2.5× the median v_n ≈ 0.04 m/s of the resting/rolling re-contacts that dominate onsets in the drum"},
    }));
    v.push_back(std::make_unique<Group<AcousticsSpec>>("acoustics", [](Scene& s) -> AcousticsSpec& { return s.acoustics; }, std::vector<Field<AcousticsSpec>>{
        {"enabled", &AcousticsSpec::enabled, "", {}, {}, "synthesise the AE signal when the scene has sensors"},
        {"method", choice(&AcousticsSpec::method, {SynthesisMethod::modal, SynthesisMethod::direct, SynthesisMethod::response}), "", {}, {}, "synthesis method: exact recursion, the paper's windowed sum, or an impulse-response convolution"},
        {"sample_rate_hz", &AcousticsSpec::sample_rate_hz, "Hz", positive(1e8), {}, "sampling rate of the signal (paper: 1e5)"},
        {"beta_per_s", &AcousticsSpec::beta_per_s, "1/s", nonneg(1e6), {}, "temporal attenuation β (Eq. 2; paper: 57)"},
        {"halving_distance_m", &AcousticsSpec::halving_distance_m, "m", positive(1e3), {}, "distance over which δ(x) = exp(−αx) halves, α = ln2/halving_distance_m (paper: 50 mm)"},
        {"amplitude_law", choice(&AcousticsSpec::amplitude_law, {AmplitudeLaw::peak_force, AmplitudeLaw::energy, AmplitudeLaw::sqrt_energy}), "", {}, {}, "how u_max scales with the impact relative to the Table 1 reference (12.7 mm steel ball at 1.2 m/s)"},
        {"window_s", &AcousticsSpec::window_s, "s", positive(10.0), {}, "direct: truncation window per impact (paper: 50 ms)"},
        {"min_attenuation", &AcousticsSpec::min_attenuation, "", closed(0.0, 1.0), {}, "impacts whose δ(x) at a sensor is below this are skipped"},
        {"response_file", &AcousticsSpec::response_file, "", {}, {}, "response: impulse response recording (WAV or CSV) of the reference impact, relative to the scene file"},
        {"counted_only", &AcousticsSpec::counted_only, "", {}, {}, "synthesise only counted impacts (v_n ≥ impacts.min_normal_velocity_mps)"},
        {"spectrum_window", choice(&AcousticsSpec::spectrum_window, {SpectrumWindow::rect, SpectrumWindow::hann}), "", {}, {}, "spectrum window (paper: rectangular)"},
        {"welch_segments", &AcousticsSpec::welch_segments, "", closed(1, 1e6), {}, "1 = one FFT over the signal; K > 1 = Welch averaging over K half-overlapping segments"},
        {"peak_band_hz", &AcousticsSpec::peak_band_hz, "Hz", positive(1e8), {}, "peak P_i = spectrum maximum within f_i ± peak_band_hz"},
        {"top_k", &AcousticsSpec::top_k, "", closed(0, 1e6), {}, "number of global top spectrum peaks reported besides P_1…P_m"},
    }));
    v.push_back(std::make_unique<ArrayGroup<ModeSpec>>("acoustics.modes", [](Scene& s) -> std::vector<ModeSpec>& { return s.acoustics.modes; }, std::vector<Field<ModeSpec>>{
        {"f_hz", &ModeSpec::f_hz, "Hz", positive(1e8), {}, "mode frequency f_i"},
        {"amplitude_pa", &ModeSpec::amplitude_pa, "Pa", nonneg(), {}, "ε·u_max of the mode at the reference impact"},
        {"phase_rad", &ModeSpec::phase_rad, "rad", closed(-100.0, 100.0), {}, "phase φ_i"},
        {"beta_per_s", &ModeSpec::beta_per_s, "1/s", nonneg(1e6), {}, "per-mode temporal attenuation; 0 = acoustics.beta_per_s"},
    }, "paper Table 1 (6 modes)"));
    v.push_back(std::make_unique<ArrayGroup<SensorSpec>>("acoustics.sensors", [](Scene& s) -> std::vector<SensorSpec>& { return s.acoustics.sensors; }, std::vector<Field<SensorSpec>>{
        {"name", &SensorSpec::name, "", {}, {}, "column name in signal.csv (default s0, s1, …)"},
        {"theta_rad", &SensorSpec::theta_rad, "rad", closed(-100.0, 100.0), {}, "drum: shell angle about +z from +x (drum frame for shell mounts, lab frame for lab mounts); the drum bottom is −π/2 ≈ −1.5708"},
        {"axial_m", &SensorSpec::axial_m, "m", closed(-100.0, 100.0), {}, "drum: axial position z"},
        {"mount", choice(&SensorSpec::mount, {SensorMount::shell, SensorMount::lab, SensorMount::plate}), "", {}, {}, "shell = rotates with the drum (wireless accelerometer); lab = fixed beside the shell; plate = on the plate (plate_impact)"},
        {"distance_m", &SensorSpec::distance_m, "m", nonneg(100.0), {}, "plate_impact: in-plane distance from the impact point"},
    }, "none (no synthesis)"));
    v.push_back(std::make_unique<Group<OutputSpec>>("output", [](Scene& s) -> OutputSpec& { return s.output; }, std::vector<Field<OutputSpec>>{
        {"vtk_every", &OutputSpec::vtk_every, "steps", nonneg(1e12), {}, "write a VTK particle snapshot (.vtp) every this many steps; 0 = none"},
        {"monitors_every", &OutputSpec::monitors_every, "steps", positive(1e12), {}, "steps between monitors.csv rows"},
        {"snapshots", &OutputSpec::snapshots, "", {}, {}, "write the final cross-section snapshot final.vtp (report Fig. 2)"},
        {"beds", choice(&OutputSpec::beds, {BedOutput::none, BedOutput::data, BedOutput::native, BedOutput::both}), "", {}, {}, "write the bed after the settling (settled.*) and at the end (final.*): `data` = LAMMPS data files (LAMMPS/LIGGGHTS read_data), `native` = millsound beds .msbed (continue bitwise), `both`"},
        {"means_window_s", &OutputSpec::means_window_s, "s", nonneg(1e5), {}, "[from, to]: rotation time (since the drum started turning) over which summary.json `window` averages the monitor samples (power, KE, wall contacts, slip); [] = the recording window"},
    }));
    v.push_back(std::make_unique<Group<PlateSpec>>("plate", [](Scene& s) -> PlateSpec& { return s.plate; }, std::vector<Field<PlateSpec>>{
        {"impact_speed_mps", &PlateSpec::impact_speed_mps, "m/s", positive(1000.0), {}, "plate_impact: speed of the ball at first contact (paper: 1.2 m/s); its normal part is impact_speed_mps · cos(incident_angle_deg)"},
        {"incident_angle_deg", &PlateSpec::incident_angle_deg, "deg", {0.0, 90.0, false, true}, {}, "plate_impact: angle of the incoming velocity from the plate normal (+y), tilted towards +x (Chung & Ooi test 4: 5–85)"},
        {"spin_rad_s", &PlateSpec::spin_rad_s, "rad/s", closed(-1e7, 1e7), {}, "plate_impact: angular velocity [w_x, w_y, w_z] of the ball at first contact; w_z > 0 moves its contact point along +x (back-spin for a ball moving along +x)", "[0, 0, 0]"},
        {"gap_m", &PlateSpec::gap_m, "m", positive(1.0), {}, "plate_impact: initial gap between ball surface and plate (flown under gravity to the contact velocity)"},
        {"after_s", &PlateSpec::after_s, "s", nonneg(10.0), {}, "plate_impact: simulated time after the contact ends"},
    }));
    v.push_back(std::make_unique<Group<CollisionSpec>>("collision", [](Scene& s) -> CollisionSpec& { return s.collision; }, std::vector<Field<CollisionSpec>>{
        {"diameter_2_m", &CollisionSpec::diameter_2_m, "m", positive(1.0), {}, "sphere_collision: diameter of sphere 2", "= particles.diameter_m"},
        {"youngs_modulus_2_pa", &CollisionSpec::youngs_modulus_2_pa, "Pa", positive(), {}, "sphere_collision: Young's modulus of sphere 2. With it, poisson_ratio_2 or density_2_kg_m3 other than the particles' the two balls are two materials: E*, G* and m* of the pair from both, its restitution, friction and rolling friction the particles' (the pair's own, as LIGGGHTS' per-type-pair values; Chung & Ooi test 8)", "= particles.youngs_modulus_pa"},
        {"poisson_ratio_2", &CollisionSpec::poisson_ratio_2, "", {kernels::kMinPoissonRatio, kernels::kMaxPoissonRatio, false, true}, {}, "sphere_collision: Poisson ratio of sphere 2", "= particles.poisson_ratio"},
        {"density_2_kg_m3", &CollisionSpec::density_2_kg_m3, "kg/m³", positive(1e7), {}, "sphere_collision: density of sphere 2 (Chung & Ooi test 8: 1000× sphere 1's)", "= particles.density_kg_m3"},
        {"velocity_1_mps", &CollisionSpec::velocity_1_mps, "m/s", closed(-1e3, 1e3), {}, "sphere_collision: velocity of sphere 1 at first contact; sphere 2 is below it, the contact normal is +y from 2 to 1, so v_1,y − v_2,y < 0 approaches", "[0, −1, 0]"},
        {"velocity_2_mps", &CollisionSpec::velocity_2_mps, "m/s", closed(-1e3, 1e3), {}, "sphere_collision: velocity of sphere 2 at first contact (Chung & Ooi test 1: ±10 m/s on the two spheres)", "[0, 0, 0]"},
        {"spin_1_rad_s", &CollisionSpec::spin_1_rad_s, "rad/s", closed(-1e7, 1e7), {}, "sphere_collision: angular velocity of sphere 1 at first contact", "[0, 0, 0]"},
        {"spin_2_rad_s", &CollisionSpec::spin_2_rad_s, "rad/s", closed(-1e7, 1e7), {}, "sphere_collision: angular velocity of sphere 2 at first contact (Chung & Ooi test 7: −spin_1, so nothing slips)", "[0, 0, 0]"},
        {"gap_m", &CollisionSpec::gap_m, "m", positive(1.0), {}, "sphere_collision: initial gap between the two surfaces"},
        {"after_s", &CollisionSpec::after_s, "s", nonneg(10.0), {}, "sphere_collision: simulated time after the contact ends"},
    }));
    return v;
  }();
  return s;
}

/// Paper Table 1 (acoustics::table1_modes, its one home) with every mode's β = acoustics.beta_per_s.
std::vector<ModeSpec> table1_modes(double beta) {
  std::vector<ModeSpec> modes;
  for (const acoustics::Mode& m : acoustics::table1_modes()) modes.push_back({m.f_hz, m.amplitude_pa, m.phase_rad, beta});
  return modes;
}

/// Inserts `value` at the dotted `key` path of `root`, creating tables on the way.
void insert_path(toml::table& root, const std::string& key, toml::node&& value, const std::string& text) {
  toml::table* t = &root;
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw SceneError(text + ": empty key component in '" + key + "'; use section.key=value");
    if (dot == std::string::npos) {
      t->insert_or_assign(part, std::move(value));
      return;
    }
    toml::node* n = t->get(part);
    if (!n) {
      t->insert(part, toml::table{});
      n = t->get(part);
    }
    if (!n->is_table())
      throw SceneError(text + ": '" + key.substr(0, dot) + "' is not a table, so '" + key + "' cannot be set");
    t = n->as_table();
    start = dot + 1;
  }
}

void check_unknown(const toml::table& root, const Context& ctx) {
  const auto& sch = schema();
  auto find = [&](const std::string& path) {
    std::vector<const Section*> out;
    for (const auto& s : sch)
      if (s->path() == path) out.push_back(s.get());
    return out;
  };
  std::string sections;
  for (const auto& s : sch)
    if (s->path().find('.') == std::string::npos && sections.find("[" + s->path() + "]") == std::string::npos)
      sections += (sections.empty() ? "" : ", ") + ("[" + s->path() + "]");
  // walk: each table's keys must be a field of a section at that path, or a sub-section.
  std::function<void(const toml::table&, const std::string&)> walk = [&](const toml::table& t, const std::string& path) {
    const auto here = find(path);
    for (const auto& [k, v] : t) {
      const std::string key(k.str());
      const std::string full = path.empty() ? key : path + "." + key;
      bool field = std::any_of(here.begin(), here.end(), [&](const Section* s) { return !s->is_array() && s->knows(key); });
      if (field) continue;
      const auto sub = find(full);
      if (!sub.empty()) {
        if (sub.front()->is_array()) {
          if (!v.is_array()) fail(ctx, v, full, "expected an array of tables ([[" + full + "]])");
          continue;
        }
        if (!v.is_table()) fail(ctx, v, full, "expected a table ([" + full + "])");
        walk(*v.as_table(), full);
        continue;
      }
      if (path.empty()) {
        std::vector<std::string> names;
        for (auto& n : split_list(sections)) names.push_back(n.substr(1, n.size() - 2));  // "[drum]" -> "drum"
        fail(ctx, v, full, "unknown section" + did_you_mean(key, names) + "; allowed sections: " + sections);
      }
      std::string keys;
      for (const Section* s : here) keys += (keys.empty() ? "" : ", ") + s->key_list();
      for (const auto& s : sch)
        if (s->path().rfind(path + ".", 0) == 0 && s->path().find('.', path.size() + 1) == std::string::npos)
          keys += ", " + s->path().substr(path.size() + 1);
      fail(ctx, v, full, "unknown key" + did_you_mean(key, split_list(keys), path + ".") + "; allowed keys in [" + path + "]: " + keys +
                             " (see drum/SCENE_KEYS.md)");
    }
  };
  walk(root, "");
}

const toml::table* table_at(const toml::table& root, const std::string& path) {
  const toml::table* t = &root;
  std::size_t start = 0;
  while (t) {
    const std::size_t dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    const toml::node* n = t->get(part);
    if (!n) return nullptr;
    t = n->as_table();
    if (dot == std::string::npos) return t;
    start = dot + 1;
  }
  return nullptr;
}

/// A check across keys fails: blamed on the --set that gave `key`, else on the scene file.
[[noreturn]] void fail_key(const Context& ctx, const std::string& key, const std::string& what) {
  throw SceneError(ctx.where(key) + ": " + key + ": " + what);
}

/// `origin`: the scene file and the --set overrides its values came from.
void resolve(Scene& s, const std::vector<std::string>& given, const Context& origin) {
  auto has = [&](const std::string& k) { return std::find(given.begin(), given.end(), k) != given.end(); };
  if (!has("scene.name")) s.name = origin.origin.empty() ? "scene" : std::filesystem::path(origin.origin).stem().string();
  // wall material inherits each key the scene leaves out from the particles
  const Material& p = s.particles.material;
  if (!has("wall.youngs_modulus_pa")) s.wall.youngs_modulus_pa = p.youngs_modulus_pa;
  if (!has("wall.poisson_ratio")) s.wall.poisson_ratio = p.poisson_ratio;
  if (!has("wall.restitution")) s.wall.restitution = p.restitution;
  if (!has("wall.friction")) s.wall.friction = p.friction;
  if (!has("wall.rolling_friction")) s.wall.rolling_friction = p.rolling_friction;
  if (!has("wall.normal_damping_coefficient")) s.wall.normal_damping_coefficient = p.normal_damping_coefficient;
  s.wall.density_kg_m3 = p.density_kg_m3;

  auto& sd = s.particles.size_distribution;
  if (sd.diameters_m.size() != sd.fractions.size())
    fail_key(origin, "particles.size_distribution", "diameters_m has " + std::to_string(sd.diameters_m.size()) +
                                                         " entries but fractions has " + std::to_string(sd.fractions.size()) + "; give one fraction per diameter");
  if (!sd.fractions.empty()) {
    double sum = 0.0;
    for (double f : sd.fractions) sum += f;
    for (double& f : sd.fractions) f /= sum;
  }
  const auto require_vector = [&](const std::string& key, const std::vector<double>& v) {
    if (v.size() != 3)
      fail_key(origin, key, "expected 3 components [x, y, z], got " + std::to_string(v.size()) + "; e.g. " + key + " = [0.0, 0.0, 0.0]");
  };
  require_vector("scene.gravity_m_s2", s.gravity_m_s2);
  require_vector("plate.spin_rad_s", s.plate.spin_rad_s);
  require_vector("collision.velocity_1_mps", s.collision.velocity_1_mps);
  require_vector("collision.velocity_2_mps", s.collision.velocity_2_mps);
  require_vector("collision.spin_1_rad_s", s.collision.spin_1_rad_s);
  require_vector("collision.spin_2_rad_s", s.collision.spin_2_rad_s);
  if (!has("collision.diameter_2_m")) s.collision.diameter_2_m = s.particles.diameter_m;
  if (!has("collision.youngs_modulus_2_pa")) s.collision.youngs_modulus_2_pa = p.youngs_modulus_pa;
  if (!has("collision.poisson_ratio_2")) s.collision.poisson_ratio_2 = p.poisson_ratio;
  if (!has("collision.density_2_kg_m3")) s.collision.density_2_kg_m3 = p.density_kg_m3;
  if (s.kind == SceneKind::sphere_collision) {
    if (s.collision.velocity_1_mps[1] - s.collision.velocity_2_mps[1] >= 0.0)
      fail_key(origin, "collision.velocity_1_mps", "the spheres do not approach: v_1,y − v_2,y = " +
                                                       fmt_double(s.collision.velocity_1_mps[1] - s.collision.velocity_2_mps[1]) +
                                                       " m/s must be < 0 (sphere 2 is below sphere 1, along −y)");
    if (!sd.diameters_m.empty())
      fail_key(origin, "particles.size_distribution", "a sphere_collision has two balls of particles.diameter_m and collision.diameter_2_m; remove the size distribution");
    if (!s.acoustics.sensors.empty())
      fail_key(origin, "acoustics.sensors", "a sphere_collision has no wall to sound: remove the sensors (plate_impact records AE)");
  }
  if (s.kind == SceneKind::drum && !(s.gravity_m_s2[0] == 0.0 && s.gravity_m_s2[2] == 0.0 && s.gravity_m_s2[1] < 0.0))
    fail_key(origin, "scene.gravity_m_s2", "a drum scene's gravity must point along −y (the bed rests at the bottom of the shell): give [0, g_y, 0] with g_y < 0, e.g. [0, -9.81, 0]");
  const double d_max = max_diameter(s);
  if (!has("drum.length_m")) s.drum.length_m = 4.0 * d_max;
  if (!has("time.skin_m")) s.time.skin_m = 2e-3 * d_max / 0.0127;  // the anchor's 2 mm skin for 12.7 mm balls
  if (s.kind == SceneKind::drum) {
    if (d_max >= 0.25 * s.drum.diameter_m)
      fail_key(origin, "particles.diameter_m", "ball diameter " + fmt_double(d_max) + " m is not small against drum.diameter_m = " +
                                                  fmt_double(s.drum.diameter_m) + " m; need d < D/4");
    const double min_length = kernels::min_periodic_length_m(0.5 * d_max, s.time.skin_m);
    if (s.drum.length_m < min_length)
      fail_key(origin, "drum.length_m", "periodic length " + fmt_double(s.drum.length_m) + " m is shorter than the neighbour search needs, 2 x (d_max + time.skin_m) = " +
                                            fmt_double(min_length) + " m (d_max = " + fmt_double(d_max) + " m, skin " + fmt_double(s.time.skin_m) +
                                            " m): raise drum.length_m (4 x d_max is the anchor's) or lower time.skin_m");
    const auto& L = s.drum.lifters;
    if (L.count > 0 && (L.height_m <= 0.0 || L.width_m <= 0.0))
      fail_key(origin, "drum.lifters", "count = " + std::to_string(L.count) + " needs height_m > 0 and width_m > 0");
    if (L.height_m >= 0.25 * s.drum.diameter_m)
      fail_key(origin, "drum.lifters.height_m", "lifter height must be below D/4 = " + fmt_double(0.25 * s.drum.diameter_m) + " m");
  }
  if (s.time.steady == SteadyMode::automatic && s.time.max_s < s.drum.ramp_s + 2.0 * s.time.steady_window_s)
    fail_key(origin, "time.max_s", "max_s = " + fmt_double(s.time.max_s) + " s leaves no room for the auto steady-state test; need max_s ≥ drum.ramp_s + 2·time.steady_window_s = " +
                                       fmt_double(s.drum.ramp_s + 2.0 * s.time.steady_window_s) + " s");
  if (!has("time.dt_s")) {  // the engine's stable step of this scene: smallest ball, ball and wall materials
    kernels::EngineConfig c = engine_config(s, false);
    if (s.kind == SceneKind::sphere_collision) c.extra_particle_materials = {collision_material_2(s)};  // sphere 2's
    s.time.dt_s = kernels::stable_dt(c, 0.5 * min_diameter(s));
  }
  if (s.acoustics.modes.empty()) s.acoustics.modes = table1_modes(s.acoustics.beta_per_s);
  for (auto& m : s.acoustics.modes)
    if (m.beta_per_s == 0.0) m.beta_per_s = s.acoustics.beta_per_s;
  for (std::size_t i = 0; i < s.acoustics.sensors.size(); ++i)
    if (s.acoustics.sensors[i].name.empty()) s.acoustics.sensors[i].name = "s" + std::to_string(i);
  const auto& w = s.output.means_window_s;
  if (!w.empty() && (w.size() != 2 || !(w[1] > w[0])))
    fail_key(origin, "output.means_window_s", "expected [from, to] with from < to (seconds of rotation), e.g. [1.0, 2.0]; [] = the recording window");
  if (!s.drum.initial_state.empty()) {
    if (s.kind != SceneKind::drum)
      fail_key(origin, "drum.initial_state", std::string("only a drum scene starts from a bed; remove the key for kind = \"") + to_string(s.kind) + "\"");
    // a path in the scene file is relative to the file; one given with --set, to the working directory.
    // Stored absolute, so the resolved scene (checkpoints, summary.json) names the same file from anywhere.
    std::filesystem::path p = s.drum.initial_state;
    if (p.is_relative() && !origin.overrides.count("drum.initial_state") && !origin.origin.empty())
      p = std::filesystem::path(origin.origin).parent_path() / p;
    s.drum.initial_state = std::filesystem::absolute(p).lexically_normal().string();
  }
  s.source = origin.origin;
}

}  // namespace

std::vector<double> number_fractions(const SizeDistribution& sd) {
  // a mass basis converts via n_i ∝ w_i / d_i³ (equal density); normalised to sum 1
  std::vector<double> n(sd.fractions);
  if (sd.basis == SizeBasis::mass)
    for (std::size_t i = 0; i < n.size(); ++i) n[i] /= std::pow(sd.diameters_m[i], 3);
  double sum = 0.0;
  for (double x : n) sum += x;
  for (double& x : n) x /= sum;
  return n;
}

const char* to_string(SceneKind kind) {
  switch (kind) {
    case SceneKind::drum: return "drum";
    case SceneKind::plate_impact: return "plate_impact";
    case SceneKind::sphere_collision: return "sphere_collision";
  }
  return "?";
}
const char* to_string(SteadyMode mode) { return mode == SteadyMode::automatic ? "auto" : "fixed"; }
const char* to_string(SizeBasis basis) { return basis == SizeBasis::number ? "number" : "mass"; }
const char* to_string(FillMethod method) { return method == FillMethod::compact ? "compact" : "pour"; }
const char* to_string(BedOutput beds) {
  switch (beds) {
    case BedOutput::none: return "none";
    case BedOutput::data: return "data";
    case BedOutput::native: return "native";
    case BedOutput::both: return "both";
  }
  return "?";
}

Material collision_material_2(const Scene& s) {
  Material m = s.particles.material;
  m.youngs_modulus_pa = s.collision.youngs_modulus_2_pa;
  m.poisson_ratio = s.collision.poisson_ratio_2;
  m.density_kg_m3 = s.collision.density_2_kg_m3;
  return m;
}

double max_diameter(const Scene& s) {
  const auto& d = s.particles.size_distribution.diameters_m;
  const double largest = d.empty() ? s.particles.diameter_m : *std::max_element(d.begin(), d.end());
  return s.kind == SceneKind::sphere_collision ? std::max(largest, s.collision.diameter_2_m) : largest;
}

double min_diameter(const Scene& s) {
  const auto& d = s.particles.size_distribution.diameters_m;
  const double smallest = d.empty() ? s.particles.diameter_m : *std::min_element(d.begin(), d.end());
  return s.kind == SceneKind::sphere_collision ? std::min(smallest, s.collision.diameter_2_m) : smallest;
}

std::int64_t fill_particle_count(const Scene& s) { return fill_particle_count(s, kBedSolidFraction); }

std::int64_t fill_particle_count(const Scene& s, double solid_fraction) {
  const double radius = 0.5 * s.drum.diameter_m;
  const double bed_solid_volume = s.drum.fill_level * std::numbers::pi * radius * radius * s.drum.length_m * solid_fraction;
  const auto& sd = s.particles.size_distribution;
  double mean_volume = std::numbers::pi * std::pow(s.particles.diameter_m, 3) / 6.0;
  if (!sd.diameters_m.empty()) {
    const std::vector<double> n = number_fractions(sd);
    mean_volume = 0.0;
    for (std::size_t i = 0; i < n.size(); ++i) mean_volume += n[i] * std::numbers::pi * std::pow(sd.diameters_m[i], 3) / 6.0;
  }
  return static_cast<std::int64_t>(std::llround(bed_solid_volume / mean_volume));
}

double run_memory_bytes(const Scene& s) {
  if (s.kind != SceneKind::drum) return 0.0;
  const double balls = static_cast<double>(s.drum.particle_count > 0 ? s.drum.particle_count : fill_particle_count(s));
  // the fill inserts up to kInsertSolidFraction / kBedSolidFraction of the nominal count
  return std::max(balls, static_cast<double>(fill_particle_count(s, kInsertSolidFraction))) * kMaxBytesPerBall;
}

double memory_limit_bytes() {
  if (const auto forced = env_number("MILLSOUND_MEMORY_BYTES"); forced && *forced > 0.0) return *forced;  // tests of the refusal
  return 0.8 * static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE));
}

Override parse_override(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SceneError("command line '--set " + text + "': expected section.key=value, e.g. --set drum.rpm=60");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

namespace {
/// The scene key an engine refusal (kernels::Engine's constructor: "EngineConfig.<field> = ...") is about.
std::string engine_key(const std::string& message, bool dt_given) {
  static const std::pair<const char*, const char*> fields[] = {
      {"EngineConfig.dt_s", nullptr},  {"EngineConfig.particle_material.", "particles."}, {"EngineConfig.wall_material.", "wall."},
      {"EngineConfig.cylinder.lifters.", "drum.lifters."}, {"EngineConfig.skin_m", "time.skin_m"}, {"EngineConfig.cylinder", "drum.diameter_m"}};
  for (const auto& [field, key] : fields) {
    if (message.rfind(field, 0) != 0) continue;
    if (!key) return dt_given ? "time.dt_s" : "time.dt_rayleigh_fraction";
    const std::string k = key;
    if (k.back() != '.') return k;
    const std::size_t end = message.find_first_of(" =", std::string(field).size());
    return k + message.substr(std::string(field).size(), end - std::string(field).size());
  }
  return "scene";
}

/// The refusals a run would otherwise meet only once it starts (issue 15: every condition of a sweep is
/// checked before the first step of any): the DEM engine's own configuration check — its constructor, given
/// the run's configuration and one probe ball of the smallest size (the time step against its stable limit,
/// materials, lifter spacing) —, the recording's means window, and the acoustics module's check of what the
/// AE synthesis at the end of the run gets (modes below the Nyquist frequency, a whole sampling rate, the
/// response file readable and at the scene's rate).
void check_before_run(const Scene& s, const Context& ctx, bool dt_given) {
  if (s.kind == SceneKind::drum) {
    kernels::ParticleInit probe;
    probe.position_m = {0.0, 0.0, 0.5 * s.drum.length_m};  // on the drum axis: no contact
    probe.radius_m = s.particles.size_distribution.diameters_m.empty() ? 0.0 : 0.5 * min_diameter(s);
    try {
      const kernels::Engine engine(engine_config(s, false), std::span<const kernels::ParticleInit>(&probe, 1));
    } catch (const std::invalid_argument& e) {
      const std::string key = engine_key(e.what(), dt_given);
      std::string what = e.what();
      if (key == "time.dt_s") what += "; lower time.dt_s, or leave it out for the stable default (time.dt_rayleigh_fraction x Rayleigh time)";
      if (key == "time.dt_rayleigh_fraction") what += "; lower time.dt_rayleigh_fraction (default 0.2)";
      throw SceneError(ctx.where(key) + ": " + key + ": the DEM engine refuses this scene: " + what);
    }
    const auto& w = s.output.means_window_s;
    if (!w.empty() && s.time.steady == SteadyMode::fixed && w[1] > s.time.steady_s + s.time.record_s + 1e-9)
      fail_key(ctx, "output.means_window_s", "the window ends at " + fmt_double(w[1]) + " s of rotation, the run turns " +
                                                 fmt_double(s.time.steady_s + s.time.record_s) +
                                                 " s (time.steady_s + time.record_s); shorten the window or turn longer");
  }
  if (!s.acoustics.enabled || s.acoustics.sensors.empty()) return;
  const acoustics::AcousticsConfig cfg = acoustics_config(s);
  try {
    cfg.validate();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    // "acoustics.modes[1].f_hz = ...": the key is the part before '[', '.' or ' ' after "acoustics."
    std::string key = what.rfind("acoustics.", 0) == 0 ? what.substr(0, what.find_first_of(" [.", 10)) : "acoustics";
    if (what.find("Nyquist") != std::string::npos && ctx.where("acoustics.sample_rate_hz") != ctx.origin) key = "acoustics.sample_rate_hz";
    throw SceneError(ctx.where(key) + ": " + what);
  }
  if (s.acoustics.method == acoustics::SynthesisMethod::response) {
    try {
      acoustics::load_response(cfg);
    } catch (const std::exception& e) {
      fail_key(ctx, "acoustics.response_file", std::string(e.what()) + " (a path in the scene file is relative to the scene file)");
    }
  }
}

/// What a resolved scene is refused for before anything runs: a bed too small to mean anything, a ball count
/// or an AE window that would exhaust memory, a method without its input.
void check_feasible(const Scene& s, const Context& ctx) {
  if (s.acoustics.method == acoustics::SynthesisMethod::response && s.acoustics.response_file.empty())
    fail_key(ctx, "acoustics.method", "\"response\" convolves the impacts with a recorded impulse response, and none is given: set "
                                      "acoustics.response_file = \"ir.wav\" (WAV or CSV), or use method modal or direct");
  if (s.kind != SceneKind::drum) return;
  const bool pinned = s.drum.particle_count > 0;
  const std::string key = pinned ? "drum.particle_count" : "drum.fill_level";
  const std::int64_t balls = pinned ? s.drum.particle_count : fill_particle_count(s);
  if (balls < kMinDrumParticles)
    fail_key(ctx, key, (pinned ? "" : "fill_level = " + fmt_double(s.drum.fill_level) + " gives ") + std::to_string(balls) +
                           " ball(s) in this drum (D = " + fmt_double(s.drum.diameter_m) + " m, L = " + fmt_double(s.drum.length_m) +
                           " m); a bed needs at least " + std::to_string(kMinDrumParticles) +
                           " balls: raise drum.fill_level or drum.length_m, or set drum.particle_count");
  const double inserted = run_memory_bytes(s) / kMaxBytesPerBall;
  const double memory = memory_limit_bytes();
  if (memory > 0.0 && inserted * kMaxBytesPerBall > memory)
    fail_key(ctx, key, fmt_double(inserted) + " balls to fill need about " + fmt_double(inserted * kMaxBytesPerBall * 1e-9) +
                           " GB (" + fmt_double(kMaxBytesPerBall) + " B per ball), above the limit of 80 % of this machine's memory, " +
                           fmt_double(memory * 1e-9) + " GB; lower drum.fill_level, drum.diameter_m or drum.length_m");
  if (s.acoustics.enabled && !s.acoustics.sensors.empty()) {
    const double values = (std::floor(s.time.record_s * s.acoustics.sample_rate_hz) + 1.0) * static_cast<double>(s.acoustics.sensors.size());
    if (values > acoustics::kMaxSignalValues)
      fail_key(ctx, "time.record_s", "the AE signal of the recording window (" + fmt_double(s.time.record_s) + " s at " +
                                         fmt_double(s.acoustics.sample_rate_hz) + " Hz x " + std::to_string(s.acoustics.sensors.size()) +
                                         " sensor(s) = " + fmt_double(values) + " values) is above the limit of " +
                                         fmt_double(acoustics::kMaxSignalValues) + "; shorten time.record_s or lower acoustics.sample_rate_hz");
  }
}
}  // namespace

namespace {
/// parse_scene, and with run_checks what a run's start refuses on this machine (check_feasible, check_before_run).
Scene parse_scene_text(const std::string& toml_text, const std::string& origin, const std::vector<Override>& overrides, bool run_checks) {
  toml::table root;
  try {
    root = toml::parse(std::string_view(toml_text), std::string_view(origin));
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw SceneError(origin + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column) +
                     ": malformed TOML: " + std::string(e.description()) + " (fix the syntax at that line)");
  }
  Context ctx{origin, {}};
  for (const auto& o : overrides) {
    const std::string text = o.given_as.empty() ? "command line '--set " + o.key + "=" + o.value + "'" : o.given_as;
    toml::table vt;
    try {
      vt = toml::parse(std::string_view("v = " + o.value), std::string_view("--set"));
    } catch (const toml::parse_error&) {
      // bare words (--set scene.kind=drum) are strings
      toml::table q;
      q.insert("v", o.value);
      vt = std::move(q);
    }
    toml::node* v = vt.get("v");
    insert_path(root, o.key, std::move(*v), text);
    ctx.overrides[o.key] = text;
  }
  check_unknown(root, ctx);
  Scene s;
  std::vector<std::string> given;
  for (const auto& sec : schema()) {
    if (sec->is_array()) {
      const std::string parent = sec->path().substr(0, sec->path().rfind('.'));
      const std::string leaf = sec->path().substr(sec->path().rfind('.') + 1);
      if (const toml::table* t = table_at(root, parent))
        if (const toml::node* n = t->get(leaf)) {
          sec->read_array(s, *n->as_array(), ctx);
          given.push_back(sec->path());
        }
      continue;
    }
    if (const toml::table* t = table_at(root, sec->path())) sec->read(s, *t, sec->path(), ctx, given);
  }
  resolve(s, given, ctx);
  if (!run_checks) return s;
  check_feasible(s, ctx);
  check_before_run(s, ctx, std::find(given.begin(), given.end(), "time.dt_s") != given.end());
  return s;
}
}  // namespace

Scene parse_scene(const std::string& toml_text, const std::string& origin, const std::vector<Override>& overrides) {
  return parse_scene_text(toml_text, origin, overrides, true);
}

Scene load_scene(const std::filesystem::path& file, const std::vector<Override>& overrides) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw SceneError(file.string() + ": is a directory, not a scene file; give a scene TOML such as drum/scenes/quick.toml "
                     "(to continue an interrupted run in a directory: millsound run --resume DIR)");
  std::ifstream in(file, std::ios::binary);
  if (!in || !std::filesystem::is_regular_file(file, ec))
    throw SceneError(file.string() + ": cannot open the scene file (check the path; shipped scenes are in drum/scenes/)");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  // a scene says what it is: an empty file (or one of comments only) would silently run every default
  bool has_keys = false;
  try {
    has_keys = !toml::parse(std::string_view(text), std::string_view(file.string())).empty();
  } catch (const toml::parse_error&) {
    has_keys = true;  // parse_scene reports the syntax error with its position
  }
  if (!has_keys)
    throw SceneError(file.string() + ": the scene file is empty (no keys); a scene names its kind and sections, e.g. "
                     "[scene] kind = \"drum\" and [drum] fill_level = 0.5 (see drum/scenes/quick.toml and drum/SCENE_KEYS.md)");
  return parse_scene(text, file.string(), overrides);
}

namespace {
toml::table resolved_table(const Scene& s) {
  toml::table root;
  for (const auto& sec : schema()) {
    const std::string& p = sec->path();
    const std::string parent = sec->is_array() ? p.substr(0, p.rfind('.')) : p;
    // find or create the (possibly nested) table at `parent`
    toml::table* t = &root;
    std::size_t start = 0;
    for (;;) {
      const std::size_t dot = parent.find('.', start);
      const std::string part = parent.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
      if (!t->get(part)) t->insert(part, toml::table{});
      t = t->get(part)->as_table();
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    sec->emit(s, *t);
  }
  return root;
}

nlohmann::json to_json(const toml::node& n) {
  if (auto t = n.as_table()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [k, v] : *t) j[std::string(k.str())] = to_json(v);
    return j;
  }
  if (auto a = n.as_array()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& v : *a) j.push_back(to_json(v));
    return j;
  }
  if (auto v = n.as_floating_point()) return v->get();
  if (auto v = n.as_integer()) return v->get();
  if (auto v = n.as_boolean()) return v->get();
  if (auto v = n.as_string()) return v->get();
  return nullptr;
}
}  // namespace

nlohmann::json scene_to_json(const Scene& s) { return to_json(resolved_table(s)); }

namespace {
/// The inverse of to_json: JSON numbers keep their kind (nlohmann tells 45.0 from 45), so the TOML types match.
void insert_json(toml::table& t, const std::string& key, const nlohmann::json& j);
void push_json(toml::array& a, const nlohmann::json& j) {
  if (j.is_object()) {
    toml::table sub;
    for (const auto& [k, v] : j.items()) insert_json(sub, k, v);
    a.push_back(std::move(sub));
  } else if (j.is_array()) {
    toml::array sub;
    for (const auto& v : j) push_json(sub, v);
    a.push_back(std::move(sub));
  } else if (j.is_number_float()) a.push_back(j.get<double>());
  else if (j.is_number_integer()) a.push_back(j.get<std::int64_t>());
  else if (j.is_boolean()) a.push_back(j.get<bool>());
  else if (j.is_string()) a.push_back(j.get<std::string>());
}
void insert_json(toml::table& t, const std::string& key, const nlohmann::json& j) {
  if (j.is_object()) {
    toml::table sub;
    for (const auto& [k, v] : j.items()) insert_json(sub, k, v);
    t.insert_or_assign(key, std::move(sub));
  } else if (j.is_array()) {
    toml::array sub;
    for (const auto& v : j) push_json(sub, v);
    t.insert_or_assign(key, std::move(sub));
  } else if (j.is_number_float()) t.insert_or_assign(key, j.get<double>());
  else if (j.is_number_integer()) t.insert_or_assign(key, j.get<std::int64_t>());
  else if (j.is_boolean()) t.insert_or_assign(key, j.get<bool>());
  else if (j.is_string()) t.insert_or_assign(key, j.get<std::string>());
}
}  // namespace

namespace {
Scene scene_of_json(const nlohmann::json& j, const std::string& origin, bool run_checks) {
  if (!j.is_object()) throw SceneError(origin + ": the scene is not a JSON object (expected summary.json's \"scene\", as scene_to_json writes it)");
  toml::table root;
  for (const auto& [k, v] : j.items()) insert_json(root, k, v);
  std::ostringstream os;
  os << toml::toml_formatter(root);
  return parse_scene_text(os.str(), origin, {}, run_checks);
}
}  // namespace

Scene scene_from_json(const nlohmann::json& j, const std::string& origin) { return scene_of_json(j, origin, true); }

Scene scene_record_from_json(const nlohmann::json& j, const std::string& origin) { return scene_of_json(j, origin, false); }

std::string scene_to_toml(const Scene& s) {
  std::ostringstream os;
  os << toml::toml_formatter(resolved_table(s));
  return os.str() + "\n";
}

std::string scene_keys_markdown() {
  std::ostringstream os;
  os << "# Scene keys\n\n"
        "<!-- Generated by `millsound keys` from the schema table in drum/src/scene.cpp; a test checks it is current. -->\n\n"
        "A scene is a TOML file with the sections below. Every key is optional; SI units throughout. Any key can be\n"
        "overridden on the command line with `--set section.key=value` (the value is parsed as TOML; bare words are\n"
        "strings). Unknown keys, wrong types and values outside the allowed range are errors that name the key,\n"
        "the file:line:column (or the `--set`), and the allowed range.\n\n"
        "**Filling level.** FL is the fraction of the drum cross-section π(D/2)² occupied by the bed, voids included.\n"
        "It is measured by volume balance: FL = ΣV_i/(φ·π(D/2)²·L), where φ (summary.json `fill_solid_fraction`) is\n"
        "the solid fraction of the bed's interior (ball centres more than 2d inside the shell and more than 2d below\n"
        "the ball-top profile), so the wall layer's and the rough surface's extra voids do not count.\n"
        "The filling inserts a surplus (φ = 0.68, at most what its lattice holds) on a loose lattice — jittered\n"
        "±0.1 d along the axis, so the layers interlock into a 3D packing — and lets it settle under gravity with\n"
        "the scene's contacts, strongly damped (e = " << fmt_double(kFillRestitution) << "), until the mean kinetic energy per ball is below\n"
        "1e-4·m g d (0.05–1 s). It then measures the packed bed's interior solid fraction φ_c\n"
        "(`fill_solid_fraction_compacted`) and removes the highest balls until N = FL·π(D/2)²·L·φ_c/(πd³/6) remain\n"
        "(for a size distribution: until their volume is FL·π(D/2)²·L·φ_c); since the interior of the cut bed is not\n"
        "that of the surplus, it keeps, of the counts within ±10 % of that one, the one whose own measured FL is\n"
        "closest to the request. The scene's own materials then take over at rest for `time.settle_s`; `fill_level` is\n"
        "measured at the end of the settling (measured 0.997–1.000 × the request at FL 0.35 and 0.5). φ_c is\n"
        "0.61–0.62 for Table 2 balls (quick.toml), 0.64–0.65 for balls softened to E = 1.5e8 Pa; the nominal count at\n"
        "φ = 0.6 (`particles_nominal`, the LIGGGHTS anchor's: 3150 balls at FL 0.35, 4500 at FL 0.5 in the paper drum)\n"
        "is kept only when the bed is too small to measure φ_c. `fill_level_envelope` is the area under the ball-top\n"
        "profile (bins of width d along x, from the shell to the highest y + r) / π(D/2)²: an upper bound that also\n"
        "counts the rough surface's and the wall layer's extra voids (measured 8–17% above FL).\n\n"
        "**Beds.** A run's bed is made by `drum.fill` or read from `drum.initial_state`. `compact` (default) is the fill above.\n"
        "`pour` makes the bed the LIGGGHTS/LAMMPS decks make: `drum.particle_count` balls (else the nominal count at\n"
        "φ = 0.6) at random non-overlapping positions inserted from the drum bottom up (random sequential addition, centres\n"
        "≥ 1.02 (r_i + r_j) apart, the insertion ceiling rising by d/4 every 2000 tries), settling with the scene's own\n"
        "contacts until the mean kinetic energy per ball is below 1e-4·m g d (0.5–3 s); its FL is measured, not cut to the\n"
        "request. A size mixture (`particles.size_distribution` with two or more classes) is poured largest first, each ball\n"
        "anywhere in the drum (no ceiling), so the sizes start mixed in height and the small balls fill the gaps of the big\n"
        "ones (in random order the 12.7 + 25.4 mm mixture jams before FL 0.5); `compact` spaces its lattice by the largest\n"
        "ball, so a wide mixture runs out of sites there: use `pour`. `drum.initial_state = \"FILE\"` starts from a given bed instead: a LAMMPS/LIGGGHTS data file (atom_style\n"
        "sphere or granular, `id type diameter density x y z [ix iy iz]`, optional Velocities `id vx vy vz wx wy wz`), a\n"
        "LAMMPS/LIGGGHTS text dump (its last frame: `id x y z` or xu…/xs…, optional `vx vy vz`, `omegax omegay omegaz` or\n"
        "`wx wy wz`, `radius` or `diameter`), a millsound VTK snapshot (final.vtp, snapshots/step_*.vtp; 9 digits) or a\n"
        "millsound bed (`.msbed`, see `output.beds`). The bed must fit the scene: drum axis z through the origin, a periodic\n"
        "z box (if the file gives one) of length drum.length_m (shifted to start at 0), the scene's ball sizes and density\n"
        "(within 1e-5), exactly drum.particle_count balls when that is pinned (otherwise the bed sets the count and\n"
        "fill_level is measured, not used), every centre inside the shell and no overlap above the engine's guard (5 % of a\n"
        "radius). Otherwise the run stops before it writes anything (exit 2), naming the file, line and fix. Balls keep the\n"
        "file's velocities and angular velocities (none given: at rest); tangential springs form anew — except from a\n"
        "`.msbed`, which restores the whole engine state and its clock, so a run started from another run's settled.msbed\n"
        "with `time.settle_s = 0` continues that run bitwise (same scene physics, time step, skin, sizes and drum required).\n"
        "`time.settle_s` still applies to an imported bed: it settles that long in the still drum first (0: turn at once).\n"
        "`output.beds` writes the bed after the settling (settled.data / settled.msbed: the state the rotation starts from)\n"
        "and at the end (final.*). The data files (atom_style sphere, read by LAMMPS' and LIGGGHTS' read_data) hold\n"
        "positions, velocities and angular velocities at %.17g, which read back to the same doubles, but no springs: a run\n"
        "from one is close to, not bitwise, the original. `millsound bed SCENE --from FILE --out FILE.data` converts any bed\n"
        "(e.g. a snapshot) into a data file. summary.json `bed` says where the run's bed came from.\n\n"
        "**Impacts.** An impact is the onset of a new particle–wall contact. Every onset is written to impacts.csv; it\n"
        "is `counted` when its normal approach speed v_n ≥ `impacts.min_normal_velocity_mps`. A ball resting or\n"
        "rolling on the wall keeps its contact and makes no onset; its micro re-contacts have v_n far below the\n"
        "threshold. summary.json reports E80/E50 over all onsets and over counted impacts.\n\n"
        "**Sweep files** (`millsound sweep`, drum/scenes/sweeps/*.toml) hold, besides scene keys: `scene` (scene file\n"
        "relative to the sweep file, or a shipped scene name), `name`, `[set]` (scene keys for every condition), `[grid]`\n"
        "(axes `\"key\" = [values]` or `{ from, to, step }`; conditions are their product, the last axis fastest),\n"
        "`[report]` (`sensor`, `peaks`, `featured`) and how the conditions start their rotation:\n"
        "`protocol = \"independent\"` (default) runs every condition from its own bed at rest as its `[set]` time.* keys\n"
        "say (the paper's fixed 4 s: `time.steady = \"fixed\"`, `time.steady_s = 4`); with `share_fill = true` (default)\n"
        "the conditions whose scenes differ only in keys that act after the settle (drum.rpm, drum.ramp_s, the time.*\n"
        "keys of rotation and recording, impacts, acoustics, scene.name) share one fill and settle in memory, bitwise the\n"
        "bed and outputs each would have made alone. `protocol = \"chain\"` runs, along `[chain] axis` (default\n"
        "`\"drum.rpm\"`), each condition from the previous one's final state: the chain's first condition fills and\n"
        "settles, then turns `[chain] first_spin_up_s` (default 4 s, the paper's) before its record; every later one starts from the\n"
        "previous condition's final.msbed (`drum.initial_state`, `time.settle_s = 0`, `drum.ramp_s = 0`) and turns\n"
        "`[chain] spin_up_s` (default 0.5 s) at its own value before its record (`time.steady = \"fixed\"`). The axis must\n"
        "act after the settle (drum.rpm, time.record_s, impacts.*, acoustics.*; not drum.fill_level). A job runs a whole\n"
        "chain; `--shard` splits whole chains; `millsound sweep --protocol independent|chain` overrides the file.\n"
        "Each condition's summary.json `scene` is the scene it ran: `millsound run` of it reproduces the condition bitwise.\n\n"
        "| key | unit | default | allowed | meaning |\n|---|---|---|---|---|\n";
  for (const auto& sec : schema()) sec->doc(os);
  return os.str();
}

}  // namespace millsound::drum
