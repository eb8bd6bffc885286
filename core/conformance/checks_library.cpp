// Library checks (the plugin file as a whole) and the config checks every component gets.
#include <dlfcn.h>

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <set>

#include <nlohmann/json.hpp>

#include "kit.hpp"

namespace hilorl::conformance {
namespace {

using json = nlohmann::json;

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string o;
  for (const auto& s : v) o += (o.empty() ? "" : sep) + s;
  return o;
}

// The raw entry of the plugin, loaded without init (so the descriptors are read as shipped).
struct RawLibrary {
  void* handle = nullptr;
  const hlr_plugin* entry = nullptr;
  explicit RawLibrary(const std::string& path) {
    handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* e = dlerror();
      fail("dlopen(" + path + ") failed: " + (e ? e : "unknown error"));
    }
    entry = static_cast<const hlr_plugin*>(dlsym(handle, HLR_PLUGIN_ENTRY_SYMBOL));
    if (!entry) fail(path + " does not export '" HLR_PLUGIN_ENTRY_SYMBOL "'");
  }
  ~RawLibrary() {
    if (handle) dlclose(handle);
  }
};

std::string version(const hlr_version& v) {
  return std::to_string(v.major) + "." + std::to_string(v.minor) + "." + std::to_string(v.patch);
}

void require_major(const hlr_plugin& e) {
  if (e.abi.major != HLR_ABI_VERSION_MAJOR)
    fail("built for ABI " + version(e.abi) + ", this kit speaks ABI " + std::to_string(HLR_ABI_VERSION_MAJOR) + "." +
         std::to_string(HLR_ABI_VERSION_MINOR) + ": the major versions must match");
}

void check_exports(Context& ctx) {
  auto syms = defined_dynamic_symbols(ctx.opt.plugin);
  std::vector<std::string> extra;
  bool has_entry = false;
  for (const auto& s : syms) {
    if (s == HLR_PLUGIN_ENTRY_SYMBOL) has_entry = true;
    else extra.push_back(s);
  }
  expect(has_entry, "the library does not export '" HLR_PLUGIN_ENTRY_SYMBOL "'");
  if (!extra.empty()) {
    std::sort(extra.begin(), extra.end());
    size_t n = extra.size();
    if (n > 8) extra.resize(8), extra.push_back("...");
    fail(std::to_string(n) + " exported symbol(s) besides " HLR_PLUGIN_ENTRY_SYMBOL ": " + join(extra, ", ") +
         " (build with hilorl_add_plugin, or hide them: -fvisibility=hidden and a version script)");
  }
}

// The API table of a component kind: its minimum size and the functions that must be present.
// Only the required ones (the headers mark the rest Optional): save_state / restore_state /
// render_svg / skill_available may be NULL without their capability flag, which the host and
// env.spec check on an instance; skill_reset / skill_status only in a table without
// get_extension (ABI 1.2 moved them into hilorl.env.skills/1); episode_start may be NULL.
struct ApiShape {
  uint32_t size;
  std::vector<std::pair<const char*, bool>> fns;  // name, present
};

ApiShape api_shape(const hlr_component& c) {
  ApiShape s{0, {}};
  auto add = [&](const char* n, const void* p) { s.fns.emplace_back(n, p != nullptr); };
  switch (c.kind) {
    case HLR_KIND_ENV: {
      auto* a = static_cast<const hlr_env_api*>(c.api);
      s.size = offsetof(hlr_env_api, skill_available);  // ABI 1.0's table; skill_available came in 1.1
      if (a->struct_size < s.size) break;
      add("destroy", (void*)a->destroy), add("last_error", (void*)a->last_error), add("get_spec", (void*)a->get_spec);
      add("reset", (void*)a->reset), add("step", (void*)a->step), add("metrics", (void*)a->metrics);
      const bool extensions = a->struct_size >= offsetof(hlr_env_api, get_extension) + sizeof(a->get_extension) && a->get_extension;
      if (!extensions) add("skill_reset", (void*)a->skill_reset), add("skill_status", (void*)a->skill_status);
      break;
    }
    case HLR_KIND_PREDICATES: {
      auto* a = static_cast<const hlr_predicates_api*>(c.api);
      s.size = sizeof(hlr_predicates_api);
      if (a->struct_size < s.size) break;
      add("destroy", (void*)a->destroy), add("last_error", (void*)a->last_error), add("bind", (void*)a->bind);
      add("count", (void*)a->count), add("describe", (void*)a->describe), add("evaluate", (void*)a->evaluate);
      break;
    }
    case HLR_KIND_POLICY: {
      auto* a = static_cast<const hlr_policy_api*>(c.api);
      s.size = sizeof(hlr_policy_api);
      if (a->struct_size < s.size) break;
      add("destroy", (void*)a->destroy), add("last_error", (void*)a->last_error), add("bind", (void*)a->bind);
      add("act", (void*)a->act), add("observe", (void*)a->observe), add("update", (void*)a->update);
      add("save", (void*)a->save), add("load", (void*)a->load);  // episode_start may be NULL
      break;
    }
    case HLR_KIND_PLANNER: {
      auto* a = static_cast<const hlr_planner_api*>(c.api);
      s.size = sizeof(hlr_planner_api);
      if (a->struct_size < s.size) break;
      add("destroy", (void*)a->destroy), add("last_error", (void*)a->last_error), add("bind", (void*)a->bind);
      add("params", (void*)a->params), add("forward", (void*)a->forward), add("backward", (void*)a->backward);
      add("schedule", (void*)a->schedule), add("explain", (void*)a->explain), add("save", (void*)a->save);
      add("load", (void*)a->load);
      break;
    }
  }
  return s;
}

void check_abi(Context& ctx) {
  RawLibrary lib(ctx.opt.plugin);
  const hlr_plugin& e = *lib.entry;
  require_major(e);
  expect(e.struct_size >= kPluginEntryMinSize, "hlr_plugin.struct_size is " + std::to_string(e.struct_size) +
                                                   ", smaller than ABI 1.1's " + std::to_string(kPluginEntryMinSize));
  expect(e.component_count == 0 || e.components != nullptr, "component_count > 0 but components is NULL");
  std::vector<std::string> problems;
  for (uint32_t i = 0; i < e.component_count; ++i) {
    const hlr_component& c = e.components[i];
    std::string who = "component " + std::to_string(i) + (c.id ? " (" + std::string(c.id) + ")" : "");
    if (c.struct_size < sizeof(hlr_component)) {
      problems.push_back(who + ": struct_size " + std::to_string(c.struct_size) + " < " + std::to_string(sizeof(hlr_component)));
      continue;
    }
    if (!c.api) {
      problems.push_back(who + ": api table is NULL");
      continue;
    }
    if (c.kind < HLR_KIND_ENV || c.kind > HLR_KIND_PLANNER) {
      problems.push_back(who + ": unknown kind " + std::to_string(c.kind));
      continue;
    }
    uint32_t have = *static_cast<const uint32_t*>(c.api);  // every api table starts with struct_size
    ApiShape s = api_shape(c);
    if (have < s.size) {
      problems.push_back(who + ": " + kind_name(c.kind) + " api struct_size " + std::to_string(have) + " < " + std::to_string(s.size));
      continue;
    }
    for (auto& [name, present] : s.fns)
      if (!present) problems.push_back(who + ": api function '" + name + "' is NULL");
  }
  expect(problems.empty(), join(problems, "; "));
  if (e.abi.minor > HLR_ABI_VERSION_MINOR)
    warn("built against ABI " + version(e.abi) + ", newer than this kit's minor " + std::to_string(HLR_ABI_VERSION_MINOR) +
         ": fields it appended are not checked");
}

void check_descriptors(Context& ctx) {
  RawLibrary lib(ctx.opt.plugin);
  const hlr_plugin& e = *lib.entry;
  require_major(e);
  std::vector<std::string> problems;
  if (!e.name || !*e.name) problems.push_back("plugin name is empty");
  if (!e.version || !*e.version) problems.push_back("plugin version is empty");
  if (e.component_count == 0) problems.push_back("the plugin has no components");
  std::set<std::string> ids;
  for (uint32_t i = 0; i < e.component_count && e.components; ++i) {
    const hlr_component& c = e.components[i];
    std::string who = "component " + std::to_string(i);
    if (!c.id || !*c.id) {
      problems.push_back(who + ": id is empty");
      continue;
    }
    std::string id = c.id;
    who += " (" + id + ")";
    if (!ids.insert(id).second) problems.push_back(who + ": id appears twice");
    if (std::any_of(id.begin(), id.end(), [](unsigned char ch) { return ch <= ' ' || ch >= 0x7f; }))
      problems.push_back(who + ": id contains whitespace or non-ASCII characters");
    if (!c.description || !*c.description) problems.push_back(who + ": description is empty");
    if (!c.create) problems.push_back(who + ": create is NULL");
    if (!c.default_config_json) {
      problems.push_back(who + ": default_config_json is NULL");
    } else {
      try {
        if (!json::parse(c.default_config_json).is_object()) problems.push_back(who + ": default_config_json is not a JSON object");
      } catch (const std::exception& ex) {
        problems.push_back(who + ": default_config_json is not valid JSON: " + ex.what());
      }
    }
  }
  // Ids are unique across plugins: a host loading the search path refuses a second provider of
  // an id, so a component that reuses a shipped (or installed) id cannot be used beside it.
  for (const auto& other : search_path_plugins(ctx.opt.plugin)) {
    Registry neighbour;
    try {
      neighbour.load_file(other);
    } catch (const std::exception&) {
      continue;  // a broken neighbour is not this plugin's problem
    }
    for (const std::string& id : ids)
      if (neighbour.find(id))
        problems.push_back("component id '" + id + "' is already provided by " + other +
                           " on the plugin search path (a host loading both refuses the second; choose another id)");
  }
  expect(problems.empty(), join(problems, "; "));
  // Unknown ids: the host looks components up by id; a miss must be an error naming the id.
  Registry reg;
  reg.load_file(ctx.opt.plugin);
  const char* bogus = "conformance.no_such_component";
  expect(reg.find(bogus) == nullptr, "lookup of an unknown id found something");
  for (uint32_t kind = HLR_KIND_ENV; kind <= HLR_KIND_PLANNER; ++kind) {
    try {
      reg.get(bogus, kind);
      fail("lookup of an unknown id did not fail");
    } catch (const Error& err) {
      expect(std::string(err.what()).find(bogus) != std::string::npos, "unknown-id error does not name the id");
    }
  }
}

// What makes an entry unusable for creating instances: the kit reports it instead of following
// the NULL pointer itself (the runtime's loader refuses such an entry too).
std::vector<std::string> unusable(const hlr_plugin& e) {
  std::vector<std::string> p;
  if (e.component_count > 0 && !e.components) {
    p.push_back("component_count is " + std::to_string(e.component_count) + " but components is NULL");
    return p;
  }
  for (uint32_t i = 0; i < e.component_count; ++i) {
    const hlr_component& c = e.components[i];
    std::string who = "component " + std::to_string(i) + (c.id ? " (" + std::string(c.id) + ")" : "");
    if (c.struct_size < sizeof(hlr_component)) p.push_back(who + ": struct_size " + std::to_string(c.struct_size) + " < " + std::to_string(sizeof(hlr_component)));
    else if (!c.create) p.push_back(who + ": create is NULL");
    else if (!c.api) p.push_back(who + ": api table is NULL");
    else if (!static_cast<const hlr_env_api*>(c.api)->destroy) p.push_back(who + ": api function 'destroy' is NULL");  // same slot in every table
  }
  return p;
}

void check_load_unload(Context& ctx) {
  constexpr int kRounds = 5;
  std::string note;
  for (int round = 0; round < kRounds; ++round) {
    void* h = dlopen(ctx.opt.plugin.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      const char* err = dlerror();
      fail("dlopen failed in round " + std::to_string(round) + ": " + (err ? err : "?"));
    }
    auto* e = static_cast<const hlr_plugin*>(dlsym(h, HLR_PLUGIN_ENTRY_SYMBOL));
    expect(e != nullptr, "no entry symbol in round " + std::to_string(round));
    require_major(*e);
    if (auto p = unusable(*e); !p.empty()) fail("cannot create instances: " + join(p, "; "));
    if (e->init) {
      hlr_status st = e->init(default_host());
      expect(st == HLR_OK, "init failed with " + status_text(st) + " in round " + std::to_string(round));
    }
    // One instance of each component, created and destroyed with defaults.
    for (uint32_t i = 0; i < e->component_count; ++i) {
      const hlr_component& c = e->components[i];
      void* self = nullptr;
      char err[1024] = {0};
      hlr_status st = c.create("{}", default_host(), &self, err, sizeof err);
      expect(st == HLR_OK && self, std::string(c.id ? c.id : "(no id)") + ": create(\"{}\") failed with " + status_text(st) + ": " + err);
      static_cast<const hlr_env_api*>(c.api)->destroy(self);  // destroy has the same slot in every table
    }
    if (e->deinit) e->deinit();
    expect(dlclose(h) == 0, "dlclose failed in round " + std::to_string(round));
    if (round == 0) {
      void* still = dlopen(ctx.opt.plugin.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NOLOAD);
      if (still) {
        note = "the library stays mapped after dlclose (unique or TLS symbols?): memory is not returned on unload";
        dlclose(still);
      }
    }
  }
  if (!note.empty()) warn(note);
}

// ---------------------------------------------------------------- config errors (every component)

void destroy_instance(const hlr_component& c, void* self) {
  if (self) static_cast<const hlr_env_api*>(c.api)->destroy(self);
}

void check_config(Context& ctx) {
  const hlr_component& c = ctx.component();
  std::vector<std::string> warnings;
  auto create = [&](const std::string& cfg, std::string* msg, char* buf = nullptr, uint32_t cap = 0) {
    void* self = reinterpret_cast<void*>(uintptr_t(1));  // must be reset to NULL on failure
    char local[2048];
    std::memset(local, 0, sizeof local);
    if (!buf) buf = local, cap = sizeof local;
    hlr_status st = c.create(cfg.c_str(), default_host(), &self, buf, cap);
    if (msg) *msg = std::string(buf, strnlen(buf, cap));
    if (st == HLR_OK) {
      expect(self != nullptr && self != reinterpret_cast<void*>(uintptr_t(1)),
             "create(" + cfg.substr(0, 40) + ") returned HLR_OK without an instance");
      destroy_instance(c, self);
    } else {
      expect(self == nullptr, "create(" + cfg.substr(0, 40) + ") failed (" + status_text(st) + ") but did not set *self to NULL");
    }
    return st;
  };
  std::string msg;
  hlr_status st = create("{}", &msg);
  expect(st == HLR_OK, "create(\"{}\") failed with " + status_text(st) + ": " + msg);
  st = create(c.default_config_json, &msg);
  expect(st == HLR_OK, "create(default_config_json) failed with " + status_text(st) + ": " + msg);
  if (ctx.opt.config != "{}") {
    std::string resolved = resolve_config(c, ctx.opt.config);
    st = create(resolved, &msg);
    expect(st == HLR_OK, "create(--config) failed with " + status_text(st) + ": " + msg);
  }
  // The host validates configs before create; these go straight to create, as a host that
  // does not validate would. Errors are required not to crash; accepting is a warning.
  std::string deep(20000, '[');
  for (const std::string& bad : {std::string("{not json"), std::string("[1, 2]"), std::string("42"), std::string("null"),
                                 std::string("{\"a\": }"), deep}) {
    st = create(bad, &msg);
    std::string shown = bad.size() > 20 ? bad.substr(0, 20) + "..." : bad;
    if (st == HLR_OK) warnings.push_back("garbage config '" + shown + "' was accepted");
    else if (msg.empty()) warnings.push_back("garbage config '" + shown + "' was rejected without a message");
  }
  const std::string key = "conformance_unknown_key";
  st = create("{\"" + key + "\": 1}", &msg);
  if (st == HLR_OK) warnings.push_back("unknown key '" + key + "' was accepted");
  else if (msg.find(key) == std::string::npos) warnings.push_back("the unknown-key error does not name the key: '" + msg + "'");
  // A wrong type for the first key.
  json defaults = json::parse(c.default_config_json);
  if (!defaults.empty()) {
    auto it = defaults.begin();
    json wrong = it->is_string() ? json(12345) : json("conformance-wrong-type");
    st = create(json{{it.key(), wrong}}.dump(), &msg);
    if (st == HLR_OK) warnings.push_back("key '" + it.key() + "' accepted a value of the wrong type");
  }
  // A small error buffer must not overflow; a NULL buffer must not crash.
  char small[72];
  std::memset(small, 0xAB, sizeof small);
  create("{\"" + key + "_with_a_long_name_to_overflow_small_buffers\": 1}", nullptr, small, 8);
  for (size_t i = 8; i < sizeof small; ++i)
    expect(static_cast<unsigned char>(small[i]) == 0xAB, "create wrote past the end of an 8-byte error buffer");
  expect(std::memchr(small, 0, 8) != nullptr || small[0] == static_cast<char>(0xAB),
         "the error message in an 8-byte buffer is not NUL-terminated");
  void* self = nullptr;
  st = c.create("{not json", default_host(), &self, nullptr, 0);
  if (st == HLR_OK) destroy_instance(c, self);
  // Through the host: unknown keys are errors naming the key.
  try {
    resolve_config(c, "{\"" + key + "\": 1}");
    fail("the host accepted an unknown key");
  } catch (const Error& e) {
    expect(std::string(e.what()).find(key) != std::string::npos, "host error does not name the key");
  }
  if (!warnings.empty()) warn(join(warnings, "; ") + " (the host validates configs, direct callers of create do not)");
}

}  // namespace

void add_library_checks(std::vector<Check>& out) {
  out.push_back({"library.exports", 0, "the library exports exactly one dynamic symbol, " HLR_PLUGIN_ENTRY_SYMBOL, check_exports});
  out.push_back({"library.abi", 0, "ABI major matches, struct sizes and api tables complete", check_abi});
  out.push_back({"library.descriptors", 0,
                 "name/version present, ids unique and clean, descriptions and default configs valid; unknown ids are errors",
                 check_descriptors});
  out.push_back({"library.load_unload", 0, "dlopen/init/create/destroy/deinit/dlclose five times over", check_load_unload});
  out.push_back({"config.errors", UINT32_MAX,
                 "create works with {} and the defaults; garbage, unknown-key and wrong-type configs give errors, not crashes",
                 check_config});
}

}  // namespace hilorl::conformance
