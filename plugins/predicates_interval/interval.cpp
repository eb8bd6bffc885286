// predicates.interval: the paper's input module (HiLoRL section 3.1, Tables 8 and 9).
//
// Each entry applies a transformation x, x+y, x-y, x+y+z or x+y-z (optionally its absolute
// value) to a tuple of observation features and bins the result by a list of edges into one
// predicate per interval [e_i, e_{i+1}); a flag entry is true when its feature is 1 (> 0.5).
// Entries are parsed and checked for shape at create; feature names and indices are resolved
// against the observation space at bind, where range errors are reported.
#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "hilorl/cpp/plugin.hpp"

namespace {

using hilorl::sdk::Error;
using hilorl::sdk::json;

constexpr const char* kId = "predicates.interval";
constexpr const char* kDefaults = R"({"predicates": []})";

enum class Transform { X, XPlusY, XMinusY, XPlusYPlusZ, XPlusYMinusZ, Flag };

struct TransformInfo {
  const char* name;
  Transform t;
  size_t arity;
};
constexpr TransformInfo kTransforms[] = {{"x", Transform::X, 1},
                                         {"x+y", Transform::XPlusY, 2},
                                         {"x-y", Transform::XMinusY, 2},
                                         {"x+y+z", Transform::XPlusYPlusZ, 3},
                                         {"x+y-z", Transform::XPlusYMinusZ, 3}};

// Shortest decimal text that reads back as the same double ("2.5", "0.002", "inf").
std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

// One configured entry: a transform over features, binned by edges (or a flag).
struct Entry {
  std::string name;              // as configured ("" = derive at bind)
  Transform t = Transform::X;
  std::vector<json> features;    // indices or names, resolved at bind
  std::vector<uint32_t> idx;     // resolved feature indices
  bool abs = false;
  std::vector<double> edges;     // empty for flags
  uint32_t first = 0;            // index of its first predicate
};

class IntervalPredicates final : public hilorl::sdk::Predicates {
 public:
  IntervalPredicates(const hilorl::sdk::Config& cfg, hilorl::sdk::Host) {
    const json& list = cfg.at("predicates");
    if (!list.is_array())
      throw Error(HLR_ERR_INVALID_ARGUMENT, std::string(kId) + ".predicates: must be an array of entries");
    for (size_t i = 0; i < list.size(); ++i) entries_.push_back(parse(list[i], i));
  }

  void bind(const hilorl::sdk::Box& box) override {
    if (bound_) throw Error(HLR_ERR_STATE, std::string(kId) + ": bind called twice");
    dim_ = box.dim();
    infos_.clear();
    for (size_t e = 0; e < entries_.size(); ++e) {
      Entry& en = entries_[e];
      en.idx.clear();
      for (size_t f = 0; f < en.features.size(); ++f) en.idx.push_back(resolve(en, e, f, box));
      en.first = static_cast<uint32_t>(infos_.size());
      describe_entry(en, box);
    }
    bound_ = true;
  }

  uint32_t count() const override {
    if (!bound_) throw Error(HLR_ERR_STATE, std::string(kId) + ": count before bind");
    return static_cast<uint32_t>(infos_.size());
  }

  const hilorl::sdk::PredicateInfo& describe(uint32_t i) const override { return infos_.at(i); }

  void evaluate(uint32_t batch, const double* obs, double* out) override {
    if (!bound_) throw Error(HLR_ERR_STATE, std::string(kId) + ": evaluate before bind");
    const size_t n = infos_.size();
    for (uint32_t b = 0; b < batch; ++b) {
      const double* o = obs + static_cast<size_t>(b) * dim_;
      double* y = out + static_cast<size_t>(b) * n;
      for (const Entry& en : entries_) {
        double v = value(en, o);
        if (en.t == Transform::Flag) {
          y[en.first] = v > 0.5 ? 1.0 : 0.0;
          continue;
        }
        for (size_t k = 0; k + 1 < en.edges.size(); ++k)
          y[en.first + k] = (v >= en.edges[k] && v < en.edges[k + 1]) ? 1.0 : 0.0;
      }
    }
  }

 private:
  static std::string where(size_t i, const std::string& name) {
    std::string s = std::string(kId) + ": predicates[" + std::to_string(i) + "]";
    if (!name.empty()) s += " ('" + name + "')";
    return s;
  }

  static Entry parse(const json& j, size_t i) {
    Entry en;
    if (!j.is_object()) throw Error(HLR_ERR_INVALID_ARGUMENT, where(i, "") + ": an entry must be a JSON object");
    if (j.contains("name")) {
      if (!j["name"].is_string() || j["name"].get<std::string>().empty())
        throw Error(HLR_ERR_INVALID_ARGUMENT, where(i, "") + ": 'name' must be a non-empty string");
      en.name = j["name"].get<std::string>();
    }
    const std::string at = where(i, en.name);
    const bool is_flag = j.contains("flag");
    for (auto it = j.begin(); it != j.end(); ++it) {
      static const char* kInterval[] = {"name", "transform", "features", "abs", "edges"};
      static const char* kFlag[] = {"name", "flag"};
      bool known = false;
      if (is_flag) {
        for (const char* k : kFlag) known = known || it.key() == k;
      } else {
        for (const char* k : kInterval) known = known || it.key() == k;
      }
      if (!known)
        throw Error(HLR_ERR_INVALID_ARGUMENT,
                    at + ": unknown key '" + it.key() + "'" +
                        (is_flag ? " (a flag entry has only 'name' and 'flag')"
                                 : " (expected name, transform, features, abs, edges or flag)"));
    }
    if (is_flag) {
      en.t = Transform::Flag;
      const json& f = j["flag"];
      if (!f.is_number_unsigned() && !f.is_string())
        throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": 'flag' must be a feature index or a feature name");
      en.features.push_back(f);
      return en;
    }
    if (!j.contains("transform") || !j["transform"].is_string())
      throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": missing 'transform' (one of x, x+y, x-y, x+y+z, x+y-z) or 'flag'");
    std::string tn = j["transform"].get<std::string>();
    size_t arity = 0;
    bool found = false;
    for (const auto& ti : kTransforms)
      if (tn == ti.name) en.t = ti.t, arity = ti.arity, found = true;
    if (!found)
      throw Error(HLR_ERR_INVALID_ARGUMENT,
                  at + ": unknown transform '" + tn + "' (expected x, x+y, x-y, x+y+z or x+y-z)");
    if (!j.contains("features") || !j["features"].is_array())
      throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": 'features' must be an array of feature indices or names");
    for (const json& f : j["features"]) {
      if (!f.is_number_unsigned() && !f.is_string())
        throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": features must be non-negative integers or names, got " + f.dump());
      en.features.push_back(f);
    }
    if (en.features.size() != arity)
      throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": transform '" + tn + "' takes " + std::to_string(arity) +
                                                " feature(s), got " + std::to_string(en.features.size()));
    if (j.contains("abs")) {
      if (!j["abs"].is_boolean()) throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": 'abs' must be true or false");
      en.abs = j["abs"].get<bool>();
    }
    if (!j.contains("edges") || !j["edges"].is_array())
      throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": 'edges' must be an array of at least 2 numbers");
    for (size_t k = 0; k < j["edges"].size(); ++k) {
      const json& e = j["edges"][k];
      double v;
      if (e.is_number()) {
        v = e.get<double>();
      } else if (e.is_string() && (e.get<std::string>() == "inf" || e.get<std::string>() == "-inf")) {
        v = e.get<std::string>() == "inf" ? std::numeric_limits<double>::infinity()
                                          : -std::numeric_limits<double>::infinity();
      } else {
        throw Error(HLR_ERR_INVALID_ARGUMENT,
                    at + ": edges[" + std::to_string(k) + "] must be a number, \"inf\" or \"-inf\", got " + e.dump());
      }
      if (!en.edges.empty() && !(v > en.edges.back()))
        throw Error(HLR_ERR_INVALID_ARGUMENT,
                    at + ": edges must be strictly increasing, but edges[" + std::to_string(k) + "] = " + num(v) +
                        (v == en.edges.back() ? " repeats" : " is below") + " edges[" + std::to_string(k - 1) +
                        "] = " + num(en.edges.back()));
      en.edges.push_back(v);
    }
    if (en.edges.size() < 2)
      throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": 'edges' needs at least 2 values (one interval), got " +
                                                std::to_string(en.edges.size()));
    return en;
  }

  static uint32_t resolve(const Entry& en, size_t e, size_t f, const hilorl::sdk::Box& box) {
    const json& v = en.features[f];
    const std::string at = where(e, en.name) + (en.t == Transform::Flag ? ": flag" : ": features[" + std::to_string(f) + "]");
    if (v.is_string()) {
      const std::string n = v.get<std::string>();
      for (uint32_t i = 0; i < box.dim(); ++i)
        if (box.names[i] == n) return i;
      throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": unknown feature name '" + n + "' in the observation space");
    }
    uint64_t i = v.get<uint64_t>();
    if (i >= box.dim())
      throw Error(HLR_ERR_INVALID_ARGUMENT, at + ": feature index " + std::to_string(i) +
                                                " out of range (the observation has " + std::to_string(box.dim()) +
                                                " features)");
    return static_cast<uint32_t>(i);
  }

  static double value(const Entry& en, const double* o) {
    double v = 0;
    switch (en.t) {
      case Transform::X:
      case Transform::Flag: v = o[en.idx[0]]; break;
      case Transform::XPlusY: v = o[en.idx[0]] + o[en.idx[1]]; break;
      case Transform::XMinusY: v = o[en.idx[0]] - o[en.idx[1]]; break;
      case Transform::XPlusYPlusZ: v = o[en.idx[0]] + o[en.idx[1]] + o[en.idx[2]]; break;
      case Transform::XPlusYMinusZ: v = o[en.idx[0]] + o[en.idx[1]] - o[en.idx[2]]; break;
    }
    return en.abs ? std::fabs(v) : v;
  }

  void describe_entry(const Entry& en, const hilorl::sdk::Box& box) {
    auto nm = [&](size_t f) { return box.names[en.idx[f]]; };
    std::string expr, fn;
    switch (en.t) {
      case Transform::X: expr = nm(0), fn = "x(" + nm(0); break;
      case Transform::Flag: expr = nm(0), fn = "flag(" + nm(0); break;
      case Transform::XPlusY: expr = nm(0) + " + " + nm(1), fn = "sum(" + nm(0) + "," + nm(1); break;
      case Transform::XMinusY: expr = nm(0) + " - " + nm(1), fn = "diff(" + nm(0) + "," + nm(1); break;
      case Transform::XPlusYPlusZ:
        expr = nm(0) + " + " + nm(1) + " + " + nm(2), fn = "sum3(" + nm(0) + "," + nm(1) + "," + nm(2);
        break;
      case Transform::XPlusYMinusZ:
        expr = nm(0) + " + " + nm(1) + " - " + nm(2), fn = "sumdiff(" + nm(0) + "," + nm(1) + "," + nm(2);
        break;
    }
    fn += ")";
    if (en.abs) expr = "|" + expr + "|", fn = "abs" + fn;
    const std::string base = en.name.empty() ? fn : en.name;
    if (en.t == Transform::Flag) {
      infos_.push_back({base, expr + " == 1", en.idx});
      return;
    }
    for (size_t k = 0; k + 1 < en.edges.size(); ++k) {
      std::string iv = "[" + num(en.edges[k]) + ", " + num(en.edges[k + 1]) + ")";
      infos_.push_back({base + "[" + num(en.edges[k]) + "," + num(en.edges[k + 1]) + ")", expr + " in " + iv, en.idx});
    }
  }

  std::vector<Entry> entries_;
  std::vector<hilorl::sdk::PredicateInfo> infos_;
  uint32_t dim_ = 0;
  bool bound_ = false;
};

const char* const kDocs = R"json({
    "predicates": "the predicate groups: [{\"name\", \"transform\" (x, x+y, x-y, x+y+z, x+y-z or flag), \"features\" (observation names), \"abs\", \"edges\"}, ...], one predicate per interval [edge_i, edge_i+1) (plugins/predicates_interval/README.md)"
})json";

const hilorl::sdk::Component kComponents[] = {hilorl::sdk::predicates_component<IntervalPredicates>(
    kId, "Interval predicates over x, x+y, x-y, x+y+z, x+y-z of observation features (optionally |.|), plus flags.",
    kDefaults, kDocs)};

}  // namespace

HLR_SDK_PLUGIN("hilorl-predicates-interval", "0.1.0", kComponents)
