#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string_view>

#include "cli.hpp"
#include "hilorl/core/error.hpp"
#include "new_plugin_templates.hpp"

namespace hilorl::cli {
namespace {

namespace fs = std::filesystem;

// NAME becomes the id (KIND.NAME), a CMake target, a file name and a C string: letters, digits,
// '_' and '-' are safe in all four.
void check_name(const std::string& name) {
  if (name.empty()) throw Error("new-plugin: NAME is empty");
  for (size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    const bool ok = std::isalnum(c) || (i > 0 && (c == '_' || c == '-'));
    if (ok) continue;
    char shown[16];
    if (c == ' ')
      std::snprintf(shown, sizeof shown, "a space");
    else if (c < 0x21 || c > 0x7e)
      std::snprintf(shown, sizeof shown, "byte 0x%02x", c);
    else
      std::snprintf(shown, sizeof shown, "'%c'", c);
    throw Error("new-plugin: NAME '" + name + "' has " + shown + " at position " + std::to_string(i + 1) +
                ": a name starts with a letter or digit and has only letters, digits, '_' and '-'");
  }
}

std::string template_text(const std::string& file) {
  for (const auto& t : kNewPluginTemplates)
    if (file == t.name) return t.text;
  throw Error("new-plugin: no template " + file);  // a build without it: a bug, not a user error
}

// Every @KEY@ of `text` replaced by its value.
std::string fill(std::string text, const std::vector<std::pair<std::string, std::string>>& values) {
  for (const auto& [key, value] : values) {
    const std::string mark = "@" + key + "@";
    for (size_t at = text.find(mark); at != std::string::npos; at = text.find(mark, at + value.size()))
      text.replace(at, mark.size(), value);
  }
  return text;
}

}  // namespace

void add_new_plugin(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("new-plugin",
                                 "Write a plugin skeleton that builds, loads and passes the conformance kit unchanged: "
                                 "CMakeLists.txt (find_package(hilorl), hilorl_add_plugin, the kit as a ctest), the "
                                 "component's source and a README. The component's id is KIND.NAME");
  struct Options {
    std::string name, kind, lang = "c", out;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("NAME", o->name, "The plugin's name: letters, digits, '_' and '-', starting with a letter or digit")
      ->required();
  cmd->add_option("--kind", o->kind, "The component's kind")
      ->required()
      ->check(CLI::IsMember({"predicates", "env", "policy", "planner"}));
  cmd->add_option("--lang", o->lang, "c (plain C11, the host's config service) or cpp (C++20, hilorl/cpp/plugin.hpp)")
      ->capture_default_str()
      ->check(CLI::IsMember({"c", "cpp"}));
  cmd->add_option("--out", o->out, "The folder to write (default: ./NAME); it must not exist or be empty");
  cmd->callback([o, &ctx] {
    check_name(o->name);
    const std::string id = o->kind + "." + o->name;
    // A host refuses a second component with an id it already has: a taken id would never load.
    if (const ComponentRecord* taken = ctx.registry().find(id))
      throw Error("new-plugin: the id " + id + " is taken (by " + taken->library->path() + "); choose another NAME");
    const fs::path out = o->out.empty() ? fs::path(o->name) : fs::path(o->out);
    std::error_code ec;
    if (fs::exists(out, ec) && !(fs::is_directory(out, ec) && fs::is_empty(out, ec)))
      throw Error("new-plugin: " + out.string() + " exists and is not an empty folder (nothing was written); choose " +
                  "another --out");
    const bool c = o->lang == "c";
    const std::string source = o->kind + (c ? ".c" : ".cpp"), target = o->name + "_" + o->kind;
    // In this order: the shared C create() first, so that its own @KEY@s are filled after it.
    const std::vector<std::pair<std::string, std::string>> values = {
        {"C_CREATE", c ? template_text("c_create.in") : ""},
        {"STATE", o->kind},  // the C skeleton's instance struct
        {"ID", id},
        {"NAME", o->name},
        {"KIND", o->kind},
        {"TARGET", target},
        {"SOURCE", source},
        {"LANG", c ? "C" : "CXX"},
        {"LANGNAME", c ? "plain C11" : "C++20"},
        {"STD", c ? "11" : "20"},
        {"COMPONENTS", c ? "" : " COMPONENTS sdk"}};  // the C++ helper needs nlohmann-json, C nothing
    fs::create_directories(out);
    for (const auto& [file, from] : {std::pair<std::string, std::string>{"CMakeLists.txt", "CMakeLists.txt.in"},
                                     {"README.md", "README.md.in"},
                                     {source, source + ".in"}}) {
      std::ofstream f(out / file);
      f << fill(template_text(from), values);
      if (!f) throw Error("new-plugin: cannot write " + (out / file).string());
    }
    std::printf("wrote %s: CMakeLists.txt, README.md, %s (component %s)\n", out.string().c_str(), source.c_str(), id.c_str());
    std::printf("next:\n  cmake -S %s -B %s/build -DCMAKE_PREFIX_PATH=<hilorl prefix> && cmake --build %s/build\n"
                "  ctest --test-dir %s/build --output-on-failure\n",
                out.string().c_str(), out.string().c_str(), out.string().c_str(), out.string().c_str());
  });
}

}  // namespace hilorl::cli
