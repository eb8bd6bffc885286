#include "hilorl/core/registry.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>

#include <nlohmann/json.hpp>

#include "hilorl/core/error.hpp"
#include "hilorl/cpp/error.hpp"

namespace fs = std::filesystem;

namespace hilorl {

namespace {

std::atomic<uint32_t> g_log_level{HLR_LOG_WARN};
std::mutex g_log_mutex;

void host_log(void*, uint32_t level, const char* source, const char* message) {
  if (level < g_log_level.load()) return;
  static const char* names[] = {"debug", "info", "warning", "error"};
  std::lock_guard<std::mutex> lock(g_log_mutex);
  std::fprintf(stderr, "[%s] %s%s%s\n", names[std::min<uint32_t>(level, 3)], source ? source : "",
               source ? ": " : "", message ? message : "");
}

const void* host_extension(void*, const char* id) {
  if (id && std::strcmp(id, HLR_EXT_HOST_CONFIG) == 0) return host_config_service();
  return nullptr;
}

const hlr_host g_host = {sizeof(hlr_host), HLR_ABI_VERSION_INIT, nullptr, &host_log, &host_extension};

std::string version_string(const hlr_version& v) {
  return std::to_string(v.major) + "." + std::to_string(v.minor) + "." + std::to_string(v.patch);
}

// The folders holding the running code: the executable, and the shared library this code is in
// (libhilorl.so when embedded). dladdr may report a bare name for the executable, so only absolute
// paths are used from it.
std::vector<fs::path> own_locations() {
  std::vector<fs::path> out;
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back(exe.parent_path());
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&own_locations), &info) && info.dli_fname && info.dli_fname[0] == '/') {
    fs::path p = fs::canonical(info.dli_fname, ec);
    if (!ec && std::find(out.begin(), out.end(), p.parent_path()) == out.end()) out.push_back(p.parent_path());
  }
  return out;
}

}  // namespace

const hlr_host* default_host() { return &g_host; }
void set_log_level(uint32_t level) { g_log_level = level; }

const char* kind_name(uint32_t kind) {
  switch (kind) {
    case HLR_KIND_ENV: return "env";
    case HLR_KIND_PREDICATES: return "predicates";
    case HLR_KIND_POLICY: return "policy";
    case HLR_KIND_PLANNER: return "planner";
    default: return "unknown";
  }
}

nlohmann::json component_listing(const hlr_plugin& entry, const hlr_component& c, const std::string& file) {
  return {{"kind", kind_name(c.kind)},
          {"id", c.id},
          {"description", c.description ? c.description : ""},
          {"file", file},
          {"plugin", entry.name ? entry.name : ""},
          {"plugin_version", entry.version ? entry.version : ""},
          {"abi_version", version_string(entry.abi)}};
}

namespace {
void add_keys(const nlohmann::json& obj, const std::string& prefix, std::vector<std::pair<std::string, nlohmann::json>>& out) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it.value().is_object() && !it.value().empty())
      add_keys(it.value(), key, out);
    else
      out.emplace_back(key, it.value());
  }
}
}  // namespace

std::vector<std::pair<std::string, nlohmann::json>> config_keys(const nlohmann::json& config) {
  std::vector<std::pair<std::string, nlohmann::json>> out;
  add_keys(config, "", out);
  return out;
}

const char* config_docs(const hlr_plugin& entry, uint32_t component) {
  const bool has = entry.struct_size >= offsetof(hlr_plugin, config_docs) + sizeof entry.config_docs && entry.config_docs;
  return has ? entry.config_docs[component] : nullptr;
}

std::string ComponentRecord::kind_name() const { return hilorl::kind_name(component->kind); }

namespace {

// The descriptor's text goes into JSON (`hilorl plugins --json`, run configs), which is UTF-8.
bool valid_utf8(const char* s) {
  try {
    (void)nlohmann::json(s).dump();
    return true;
  } catch (const nlohmann::json::type_error&) {
    return false;
  }
}

// The docs name keys the defaults have, one line of text each (stale docs are refused).
void check_config_docs(const hlr_component& c, const char* docs, const std::string& path) {
  const std::string where = "plugin " + path + ": the config docs of component '" + c.id + "'";
  nlohmann::json d, defaults;
  try {
    d = nlohmann::json::parse(docs);
    defaults = nlohmann::json::parse(c.default_config_json ? c.default_config_json : "{}");
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + " (or its defaults) are not valid JSON: " + e.what());
  }
  if (!d.is_object()) throw Error(where + " are not a JSON object");
  const auto keys = config_keys(defaults);
  for (auto it = d.begin(); it != d.end(); ++it) {
    if (std::none_of(keys.begin(), keys.end(), [&](const auto& k) { return k.first == it.key(); }))
      throw Error(where + " name '" + sdk::excerpt(it.key()) + "', which is not a key of its default config");
    if (!it.value().is_string()) throw Error(where + ": the meaning of '" + it.key() + "' is not a string");
  }
}

// Ids are tokens written in configs and on command lines: "env.highway".
bool valid_id(const char* id) {
  for (const char* p = id; *p; ++p)
    if (*p <= ' ' || *p > '~') return false;
  return true;
}

}  // namespace

void check_plugin_entry(const hlr_plugin& entry, const std::string& path) {
  if (entry.abi.major != HLR_ABI_VERSION_MAJOR) {
    hlr_version ours = HLR_ABI_VERSION_INIT;
    throw Error("plugin " + path + " was built for hilorl ABI " + version_string(entry.abi) +
                " but this runtime has ABI " + version_string(ours) + " (the major versions must match)");
  }
  if (entry.struct_size < kPluginEntryMinSize)
    throw Error("plugin " + path + ": malformed hlr_plugin_entry (struct_size " +
                std::to_string(entry.struct_size) + ", expected at least " + std::to_string(kPluginEntryMinSize) + ")");
  if (!entry.components)
    throw Error("plugin " + path + ": malformed hlr_plugin_entry (component_count " + std::to_string(entry.component_count) +
                " but components is NULL)");
  for (const auto& [what, text] : {std::pair{"name", entry.name}, std::pair{"version", entry.version}})
    if (text && !valid_utf8(text)) throw Error("plugin " + path + ": its " + what + " is not valid UTF-8");
  for (uint32_t i = 0; i < entry.component_count; ++i) {
    const hlr_component& c = entry.components[i];
    if (!c.id || !*c.id || !c.create || !c.api)
      throw Error("plugin " + path + ": component " + std::to_string(i) + " has no id, create function or api table");
    if (!valid_id(c.id))
      throw Error("plugin " + path + ": component " + std::to_string(i) + " has the id '" + sdk::excerpt(c.id) +
                  "', which is not printable ASCII without spaces (like 'env.highway')");
    if (c.description && !valid_utf8(c.description))
      throw Error("plugin " + path + ": the description of component '" + c.id + "' is not valid UTF-8");
    if (const char* docs = config_docs(entry, i)) check_config_docs(c, docs, path);
    for (uint32_t j = 0; j < i; ++j)
      if (std::strcmp(entry.components[j].id, c.id) == 0)
        throw Error("component id '" + std::string(c.id) + "' appears twice in " + path);
  }
}

std::shared_ptr<PluginLibrary> PluginLibrary::open(const std::string& path, const hlr_host* host) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error("plugin file not found: " + path);
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    throw Error("cannot load plugin " + path + ": " + (why ? why : "dlopen failed"));
  }
  std::shared_ptr<PluginLibrary> lib(new PluginLibrary());
  lib->path_ = path;
  lib->handle_ = handle;
  auto* entry = static_cast<const hlr_plugin*>(dlsym(handle, HLR_PLUGIN_ENTRY_SYMBOL));
  if (!entry)
    throw Error("not a hilorl plugin: " + path + " has no exported symbol '" HLR_PLUGIN_ENTRY_SYMBOL "'");
  check_plugin_entry(*entry, path);
  if (entry->init) {
    hlr_status st = entry->init(host);
    if (st != HLR_OK) throw Error("plugin " + path + ": init failed with status " + std::to_string(st));
  }
  lib->entry_ = entry;
  return lib;
}

std::shared_ptr<PluginLibrary> PluginLibrary::in_process(const hlr_plugin& entry, const std::string& name,
                                                         const hlr_host* host, std::shared_ptr<void> owner) {
  const std::string path = "in-process:" + name;
  check_plugin_entry(entry, path);
  std::shared_ptr<PluginLibrary> lib(new PluginLibrary());
  lib->path_ = path;
  lib->owner_ = std::move(owner);
  if (entry.init) {
    hlr_status st = entry.init(host);
    if (st != HLR_OK) throw Error("plugin " + path + ": init failed with status " + std::to_string(st));
  }
  lib->entry_ = &entry;
  return lib;
}

PluginLibrary::~PluginLibrary() {
  if (entry_ && entry_->deinit) entry_->deinit();
  if (handle_) dlclose(handle_);
}

std::string PluginLibrary::abi_version() const { return version_string(entry_->abi); }

void Registry::load_file(const std::string& path) {
  std::error_code ec;
  fs::path canon = fs::weakly_canonical(fs::absolute(path), ec);
  std::string p = ec ? path : canon.string();
  for (const auto& lib : libraries_)
    if (lib->path() == p) return;  // the same file seen twice on the search path
  add_library(PluginLibrary::open(p, host_));
}

void Registry::add_in_process(const hlr_plugin& entry, const std::string& name, std::shared_ptr<void> owner) {
  for (const auto& lib : libraries_)
    if (lib->path() == "in-process:" + name) throw Error("an in-process plugin named '" + name + "' is already registered");
  add_library(PluginLibrary::in_process(entry, name, host_, std::move(owner)));
}

void Registry::add_library(std::shared_ptr<PluginLibrary> lib) {
  const hlr_plugin& e = lib->entry();
  for (uint32_t i = 0; i < e.component_count; ++i) {
    const hlr_component* c = &e.components[i];
    if (const ComponentRecord* other = find(c->id))
      throw Error("duplicate component id '" + std::string(c->id) + "': provided by both " +
                  other->library->path() + " and " + lib->path());
  }
  for (uint32_t i = 0; i < e.component_count; ++i) components_.push_back({&e.components[i], lib});
  libraries_.push_back(std::move(lib));
}

namespace {

// Every *.so in a folder, sorted by name; a file is itself.
std::vector<std::string> plugin_files(const std::string& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return {path};
  std::vector<std::string> files;
  for (const auto& f : fs::directory_iterator(path, ec))
    if (f.is_regular_file() && f.path().extension() == ".so") files.push_back(f.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

void Registry::load_path(const std::string& path) {
  for (const auto& f : plugin_files(path)) load_file(f);
}

std::vector<std::string> Registry::search_path() {
  std::vector<std::string> out;
  if (const char* env = std::getenv("HILORL_PLUGIN_PATH")) {
    std::string s(env);
    size_t start = 0;
    while (start <= s.size()) {
      size_t end = s.find(':', start);
      if (end == std::string::npos) end = s.size();
      // An empty element would mean the current directory: never search it implicitly.
      if (end > start) out.push_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  // The binary is in bin/ (HILORL_BIN_TO_PLUGINS) and libhilorl.so in lib/ (HILORL_LIB_TO_PLUGINS).
  for (const fs::path& here : own_locations()) {
    for (const char* rel : {HILORL_BIN_TO_PLUGINS, HILORL_LIB_TO_PLUGINS}) {
      std::error_code ec;
      fs::path p = fs::weakly_canonical(here / rel, ec);
      if (!ec && fs::is_directory(p, ec) && std::find(out.begin(), out.end(), p.string()) == out.end())
        out.push_back(p.string());
    }
  }
  return out;
}

void Registry::skip(const std::string& path, const std::string& reason) {
  skipped_.push_back({path, reason});
  if (host_ && host_->log) host_->log(host_->ctx, HLR_LOG_WARN, "plugins", ("skipped " + path + ": " + reason).c_str());
}

void Registry::load_search_path() {
  for (const auto& entry : search_path()) {
    std::error_code ec;
    if (!fs::exists(entry, ec)) {
      skip(entry, "named in HILORL_PLUGIN_PATH but does not exist");
      continue;
    }
    for (const auto& f : plugin_files(entry)) {
      try {
        load_file(f);
      } catch (const Error& e) {
        skip(f, e.what());
      }
    }
  }
}

const ComponentRecord* Registry::find(const std::string& id) const {
  for (const auto& c : components_)
    if (id == c.component->id) return &c;
  return nullptr;
}

std::vector<std::string> Registry::ids(uint32_t kind) const {
  std::vector<std::string> out;
  for (const auto& c : components_)
    if (c.component->kind == kind) out.emplace_back(c.component->id);
  return out;
}

const ComponentRecord& Registry::get(const std::string& id, uint32_t kind) const {
  const ComponentRecord* c = find(id);
  if (c && c->component->kind == kind) return *c;
  std::string known;
  for (const auto& k : ids(kind)) known += (known.empty() ? "" : ", ") + k;
  if (c)
    throw Error("component '" + id + "' is a " + c->kind_name() + ", not a " + kind_name(kind));
  throw Error("no " + std::string(kind_name(kind)) + " component with id '" + id + "' is loaded (loaded: " +
              (known.empty() ? "none" : known) + ")");
}

}  // namespace hilorl
