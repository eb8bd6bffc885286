// hilorl-conformance: checks every component of a plugin against the ABI contract.
//
// The parent process never loads the plugin. It asks a child for the component list, then runs
// every check in a fresh child (fork + exec of this binary with a hidden flag), so a crash is
// reported as "crash" with its signal, a hang as "timeout", and the kit carries on. A child
// writes its one-line JSON result to a dedicated pipe; its stdout and stderr are captured and
// shown with failures.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "hilorl/core/plugin_calls.hpp"
#include "kit.hpp"

using json = nlohmann::json;

namespace hilorl::conformance {

const std::vector<Check>& all_checks() {
  static const std::vector<Check> checks = [] {
    std::vector<Check> c;
    add_library_checks(c);
    add_env_checks(c);
    add_model_checks(c);
    return c;
  }();
  return checks;
}


namespace {

struct Result {
  std::string check, component;
  Status status = Status::Pass;
  std::string reason;
  std::string output;  // the child's stdout + stderr (tail), for fail / crash / timeout
  double seconds = 0;
  bool randomised = false;
};

// ------------------------------------------------------------------------ child side

void write_result(int fd, Status st, const std::string& reason) {
  std::string line = json{{"status", status_name(st)}, {"reason", reason}}.dump() + "\n";
  const char* p = line.data();
  size_t left = line.size();
  while (left > 0) {
    ssize_t n = write(fd, p, left);
    if (n <= 0) break;
    p += n;
    left -= static_cast<size_t>(n);
  }
}

// --list: the components of the plugin, as JSON.
int child_list(const Options& opt, int fd) {
  json out;
  try {
    Registry reg;
    reg.load_file(opt.plugin);
    json comps = json::array();
    for (const auto& c : reg.components())
      comps.push_back({{"id", c.component->id}, {"kind", c.component->kind}});
    const hlr_plugin& e = reg.components().empty() ? hlr_plugin{} : reg.components()[0].library->entry();
    out = {{"components", comps},
           {"name", e.name ? e.name : ""},
           {"version", e.version ? e.version : ""},
           {"abi", reg.components().empty() ? "" : reg.components()[0].library->abi_version()}};
  } catch (const std::exception& e) {
    out = {{"error", e.what()}};
  }
  std::string line = out.dump() + "\n";
  if (write(fd, line.data(), line.size()) < 0) return 1;
  return 0;
}

int child_run(const Options& opt, const std::string& name, int fd) {
  const Check* check = nullptr;
  for (const auto& c : all_checks())
    if (c.name == name) check = &c;
  if (!check) {
    write_result(fd, Status::Fail, "unknown check '" + name + "'");
    return 0;
  }
  Status st = Status::Pass;
  std::string reason;
  {
    Context ctx;
    ctx.opt = opt;
    st = run_guarded(ctx, [&] {
      if (check->kind != 0) {
        ctx.registry = std::make_unique<Registry>();
        ctx.registry->load_file(opt.plugin);
        ctx.record = ctx.registry->find(opt.component);
        if (!ctx.record) fail("component '" + opt.component + "' is not in " + opt.plugin);
      }
      check->run(ctx);
    }, reason);
    // Instances made by the check are gone; unloading happens here, so a crash in deinit or
    // dlclose is attributed to this check rather than lost.
  }
  write_result(fd, st, reason);
  return 0;
}

// ------------------------------------------------------------------------ parent side

struct ChildRun {
  bool got_result = false;
  json result;
  std::string output;
  bool timed_out = false;
  int wait_status = 0;
  double seconds = 0;
};

std::string signal_text(int sig) {
  const char* d = strsignal(sig);
  return "signal " + std::to_string(sig) + (d ? std::string(" (") + d + ")" : "");
}

// Run this binary with `args` (plus --result-fd), collect its result line and output.
ChildRun spawn(const std::vector<std::string>& args, double timeout_s) {
  ChildRun run;
  int res[2], out[2];
  if (pipe2(res, O_CLOEXEC) != 0 || pipe2(out, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  auto t0 = std::chrono::steady_clock::now();
  pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    setpgid(0, 0);  // a process group of its own, so a timeout kills whatever it started
    dup2(out[1], 1);
    dup2(out[1], 2);
    int rfd = dup(res[1]);  // without O_CLOEXEC: survives exec
    std::vector<std::string> a = args;
    a.push_back("--result-fd");
    a.push_back(std::to_string(rfd));
    std::vector<char*> argv;
    std::string self = "/proc/self/exe";
    argv.push_back(self.data());
    for (auto& s : a) argv.push_back(s.data());
    argv.push_back(nullptr);
    execv("/proc/self/exe", argv.data());
    _exit(127);
  }
  setpgid(pid, pid);
  close(res[1]);
  close(out[1]);
  std::string result_text;
  const auto deadline = t0 + std::chrono::duration<double>(timeout_s);
  struct pollfd fds[2] = {{res[0], POLLIN, 0}, {out[0], POLLIN, 0}};
  int open_fds = 2;
  char buf[4096];
  while (open_fds > 0) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      run.timed_out = true;
      break;
    }
    int n = poll(fds, 2, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (n < 0 && errno != EINTR) break;
    for (auto& f : fds) {
      if (f.fd < 0 || !(f.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      ssize_t k = read(f.fd, buf, sizeof buf);
      if (k <= 0) {
        close(f.fd);
        f.fd = -1;
        --open_fds;
        continue;
      }
      std::string& dst = f.fd == res[0] ? result_text : run.output;
      dst.append(buf, static_cast<size_t>(k));
      if (run.output.size() > 64 * 1024) run.output.erase(0, run.output.size() - 32 * 1024);
    }
  }
  if (run.timed_out) kill(-pid, SIGKILL);
  for (auto& f : fds)
    if (f.fd >= 0) close(f.fd);
  // A child may close its output (e.g. fork a daemon) yet live on: wait within the deadline.
  while (true) {
    pid_t w = waitpid(pid, &run.wait_status, WNOHANG);
    if (w == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      run.timed_out = true;
      kill(-pid, SIGKILL);
      waitpid(pid, &run.wait_status, 0);
      break;
    }
    usleep(2000);
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  size_t nl = result_text.find('\n');
  if (nl != std::string::npos) {
    try {
      run.result = json::parse(result_text.substr(0, nl));
      run.got_result = true;
    } catch (const std::exception&) {
    }
  }
  return run;
}

std::string tail(const std::string& s, size_t lines) {
  size_t pos = s.size();
  for (size_t i = 0; i <= lines && pos > 0; ++i) {
    size_t p = s.rfind('\n', pos - 1);
    if (p == std::string::npos) return s;
    if (i < lines) pos = p;
  }
  return s.substr(pos == s.size() ? 0 : pos + 1);
}

Result classify(const ChildRun& run, double timeout_s) {
  Result r;
  r.seconds = run.seconds;
  if (run.timed_out) {
    r.status = Status::Timeout;
    r.reason = "no result within " + fmt(timeout_s) + " s (killed)";
  } else if (run.got_result) {
    std::string s = run.result.value("status", "fail");
    r.reason = run.result.value("reason", "");
    for (Status st : {Status::Pass, Status::Fail, Status::Skip, Status::Warn})
      if (s == status_name(st)) r.status = st;
    if (WIFSIGNALED(run.wait_status)) {
      // The check finished, but the process died while exiting (static destructors, dlclose).
      r.status = Status::Crash;
      r.reason = "crashed after the check while exiting: " + signal_text(WTERMSIG(run.wait_status));
    }
  } else if (WIFSIGNALED(run.wait_status)) {
    r.status = Status::Crash;
    r.reason = "crashed: " + signal_text(WTERMSIG(run.wait_status));
  } else {
    r.status = Status::Crash;
    r.reason = "the process exited with code " + std::to_string(WEXITSTATUS(run.wait_status)) +
               " without a result (the plugin called exit or abort?)";
  }
  if (r.status == Status::Fail || r.status == Status::Crash || r.status == Status::Timeout) r.output = tail(run.output, 20);
  return r;
}

std::vector<std::string> forward_args(const Options& o) {
  return {o.plugin,        "--seed",       std::to_string(o.seed), "--config",    o.config,
          "--env",         o.env.empty() ? std::string("-") : o.env, "--env-config", o.env_config,
          "--max-steps",   std::to_string(o.max_steps)};
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (unsigned char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default:
        if (c < 0x20 && c != '\n' && c != '\t') o += ' ';
        else o += static_cast<char>(c);
    }
  }
  return o;
}

void write_junit(const std::string& path, const std::string& plugin, const std::vector<Result>& results) {
  size_t failures = 0, errors = 0, skipped = 0;
  double total = 0;
  for (const auto& r : results) {
    failures += r.status == Status::Fail;
    errors += r.status == Status::Crash || r.status == Status::Timeout;
    skipped += r.status == Status::Skip;
    total += r.seconds;
  }
  std::ofstream f(path);
  if (!f) throw std::runtime_error("--junit: cannot write '" + path + "'");
  f << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n"
    << "  <testsuite name=\"hilorl-conformance\" tests=\"" << results.size() << "\" failures=\"" << failures
    << "\" errors=\"" << errors << "\" skipped=\"" << skipped << "\" time=\"" << fmt(total) << "\">\n"
    << "    <properties><property name=\"plugin\" value=\"" << xml_escape(plugin) << "\"/></properties>\n";
  for (const auto& r : results) {
    f << "    <testcase classname=\"" << xml_escape(r.component) << "\" name=\"" << xml_escape(r.check)
      << "\" time=\"" << fmt(r.seconds) << "\"";
    std::string msg = xml_escape(r.reason);
    switch (r.status) {
      case Status::Pass: f << "/>\n"; continue;
      case Status::Warn: f << "><system-out>warning: " << msg << "</system-out></testcase>\n"; continue;
      case Status::Skip: f << "><skipped message=\"" << msg << "\"/></testcase>\n"; continue;
      case Status::Fail: f << "><failure message=\"" << msg << "\">" << xml_escape(r.output) << "</failure></testcase>\n"; continue;
      default:
        f << "><error type=\"" << status_name(r.status) << "\" message=\"" << msg << "\">" << xml_escape(r.output)
          << "</error></testcase>\n";
    }
  }
  f << "  </testsuite>\n</testsuites>\n";
}

bool selected(const std::vector<std::string>& patterns, const std::string& name) {
  if (patterns.empty()) return true;
  for (const auto& p : patterns) {
    if (p == name) return true;
    if (!p.empty() && p.back() == '.' && name.rfind(p, 0) == 0) return true;  // "env." = every env check
    if (!p.empty() && p.back() == '*' && name.rfind(p.substr(0, p.size() - 1), 0) == 0) return true;
  }
  return false;
}

bool is_randomised(const std::string& name) {
  // Checks that draw inputs from the seed (their failures print the replay command).
  for (const char* n : {"env.", "predicates.range", "predicates.batch", "policy.", "planner."})
    if (name.rfind(n, 0) == 0) return true;
  return false;
}

std::string shell_quote(const std::string& s) {
  if (s.find_first_of(" '\"{}[]$*?;&|<>()\\") == std::string::npos && !s.empty()) return s;
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

}  // namespace
}  // namespace hilorl::conformance

int main(int argc, char** argv) {
  using namespace hilorl::conformance;
  // The kit checks plugin outputs itself and reports more than the runtime's checks would (the
  // observation, the episode it came from), so those stay off here.
  hilorl::set_output_checks(false);
  CLI::App app{"hilorl-conformance: check a hilorl plugin against the ABI contract. Each check runs in\n"
               "its own process; crashes and hangs are reported and the kit carries on."};
  Options opt;
  std::string seed_text;
  bool as_json = false;
  std::string junit;
  double timeout = 60;
  std::vector<std::string> only;
  bool list_checks = false;
  // Hidden: the child modes.
  std::string run_check;
  bool list_components = false;
  int result_fd = -1;

  app.add_option("plugin", opt.plugin, "The plugin file (.so) to check");
  app.add_option("--component", opt.component, "Check only this component id (default: every component)");
  app.add_option("--seed", seed_text, "Seed of the randomised checks (default: a fresh one, printed for replay)");
  app.add_option("--config", opt.config, "JSON config of the tested component (default {})");
  app.add_option("--env", opt.env,
                 "Environment id supplying the observation space (and, for predicates.interval, the default "
                 "predicates) to predicate generators and policies; looked up in the plugin, then the search path");
  app.add_option("--env-config", opt.env_config, "JSON config of that environment (default {})");
  app.add_option("--max-steps", opt.max_steps, "Cap on the steps of one episode in the environment checks")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1000000u));
  app.add_flag("--json", as_json, "Print the results as JSON instead of text");
  app.add_option("--junit", junit, "Also write the results as JUnit XML to this file");
  app.add_option("--timeout", timeout, "Seconds one check may take before it is killed")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--check", only, "Run only this check (repeatable; 'env.' or 'env.*' selects a group)")
      ->allow_extra_args(false);
  app.add_flag("--list-checks", list_checks, "List the checks and what each asserts, then exit");
  app.add_option("--run-check", run_check)->group("");
  app.add_flag("--list-components", list_components)->group("");
  app.add_option("--result-fd", result_fd)->group("");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (opt.env == "-") opt.env.clear();
  if (opt.component == "-") opt.component.clear();

  if (list_checks) {
    for (const auto& c : all_checks())
      std::printf("%-26s %-11s %s\n", c.name.c_str(), c.kind == 0 ? "library" : c.kind == UINT32_MAX ? "any" : hilorl::kind_name(c.kind), c.what.c_str());
    return 0;
  }
  if (opt.plugin.empty()) {
    std::fprintf(stderr, "hilorl-conformance: a plugin file is required (see --help)\n");
    return 2;
  }
  try {
    opt.seed = seed_text.empty() ? (static_cast<uint64_t>(std::random_device{}()) << 32 | std::random_device{}()) % 1000000007ull
                                 : std::stoull(seed_text);
  } catch (const std::exception&) {
    std::fprintf(stderr, "hilorl-conformance: --seed: '%s' is not an unsigned integer\n", seed_text.c_str());
    return 2;
  }
  // Every --check must name a check or a group of them: a typo must not run nothing and pass.
  {
    std::vector<std::string> unknown;
    for (const auto& p : only) {
      bool any = p == "library.load";  // the discovery step, always run
      for (const auto& c : all_checks()) any = any || selected({p}, c.name);
      if (!any) unknown.push_back(p);
    }
    if (!unknown.empty()) {
      std::string names, groups;
      for (const auto& c : all_checks()) {
        names += (names.empty() ? "" : ", ") + c.name;
        std::string g = c.name.substr(0, c.name.find('.') + 1);
        if (groups.find(g) == std::string::npos) groups += (groups.empty() ? "" : ", ") + g;
      }
      for (const auto& u : unknown) std::fprintf(stderr, "hilorl-conformance: --check: no check or group named '%s'\n", u.c_str());
      std::fprintf(stderr, "valid checks: library.load, %s\nvalid groups (NAME. or NAME.*): %s\n", names.c_str(), groups.c_str());
      return 2;
    }
  }
  if (list_components) return child_list(opt, result_fd);
  if (!run_check.empty()) return child_run(opt, run_check, result_fd);

  {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(opt.plugin, ec)) {
      std::fprintf(stderr, "hilorl-conformance: plugin file not found: %s\n", opt.plugin.c_str());
      return 2;
    }
    opt.plugin = std::filesystem::absolute(opt.plugin).string();
  }

  // Configs: a JSON object, or a file holding one (checked here once, not in every child).
  for (auto [value, name] : {std::pair{&opt.config, "--config"}, std::pair{&opt.env_config, "--env-config"}}) {
    std::string text = *value;
    if (text.find_first_not_of(" \t\n") != std::string::npos && text[text.find_first_not_of(" \t\n")] != '{') {
      std::ifstream f(text);
      if (!f) {
        std::fprintf(stderr, "hilorl-conformance: %s: '%s' is neither a JSON object nor a readable file\n", name, text.c_str());
        return 2;
      }
      std::stringstream ss;
      ss << f.rdbuf();
      text = ss.str();
    }
    try {
      if (!json::parse(text).is_object()) throw std::runtime_error("not a JSON object");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hilorl-conformance: %s: not a JSON object: %s\n", name, e.what());
      return 2;
    }
    *value = json::parse(text).dump();
  }

  std::vector<Result> results;
  std::string plugin_desc;
  // Discover the components in a child (loading may crash or hang too).
  std::vector<std::pair<std::string, uint32_t>> components;
  {
    auto args = forward_args(opt);
    args.push_back("--list-components");
    ChildRun run = spawn(args, timeout);
    Result r = classify(run, timeout);
    r.check = "library.load";
    r.component = "library";
    if (run.got_result && run.result.contains("error")) {
      r.status = Status::Fail;
      r.reason = run.result["error"].get<std::string>();
    } else if (run.got_result) {
      for (const auto& c : run.result["components"]) components.emplace_back(c["id"].get<std::string>(), c["kind"].get<uint32_t>());
      plugin_desc = run.result.value("name", "") + " " + run.result.value("version", "") + ", ABI " + run.result.value("abi", "");
      r.status = Status::Pass;
      r.reason = std::to_string(components.size()) + " component(s)";
    }
    results.push_back(r);
  }
  if (!opt.component.empty()) {
    bool found = false;
    for (auto& c : components) found = found || c.first == opt.component;
    if (!found && results[0].status == Status::Pass) {
      std::string known;
      for (auto& c : components) known += (known.empty() ? "" : ", ") + c.first;
      results.push_back({"library.component", opt.component, Status::Fail,
                         "no component '" + opt.component + "' in the plugin (it has: " + known + ")", "", 0, false});
    }
  }

  if (!as_json)
    std::printf("hilorl-conformance: %s (%s), seed %llu\n", opt.plugin.c_str(),
                plugin_desc.empty() ? "not loadable" : plugin_desc.c_str(), static_cast<unsigned long long>(opt.seed));
  auto print_result = [&](const Result& r) {
    if (as_json) return;
    std::string st = status_name(r.status);
    for (auto& ch : st) ch = static_cast<char>(std::toupper(ch));
    std::printf("  %-8s %-24s %-24s %s\n", st.c_str(), r.check.c_str(), r.component.c_str(), r.reason.c_str());
    bool bad = r.status == Status::Fail || r.status == Status::Crash || r.status == Status::Timeout;
    if (bad && r.randomised)
      std::printf("           replay: hilorl-conformance %s --component %s --check %s --seed %llu%s\n",
                  shell_quote(opt.plugin).c_str(), shell_quote(r.component).c_str(), r.check.c_str(),
                  static_cast<unsigned long long>(opt.seed),
                  opt.config == "{}" ? "" : (" --config " + shell_quote(opt.config)).c_str());
    if (bad && !r.output.empty()) {
      std::istringstream in(r.output);
      for (std::string line; std::getline(in, line);) std::printf("           | %s\n", line.c_str());
    }
    std::fflush(stdout);
  };
  for (const auto& r : results) print_result(r);

  // Library checks, then each component's checks of its kind.
  std::vector<std::pair<const Check*, std::string>> plan;
  for (const auto& c : all_checks())
    if (c.kind == 0 && selected(only, c.name)) plan.emplace_back(&c, "library");
  for (const auto& [id, kind] : components) {
    if (!opt.component.empty() && id != opt.component) continue;
    for (const auto& c : all_checks())
      if ((c.kind == kind || c.kind == UINT32_MAX) && selected(only, c.name)) plan.emplace_back(&c, id);
  }
  if (!only.empty() && plan.empty() && results.size() == 1 && results[0].status == Status::Pass) {
    std::string have;
    for (const auto& [id, kind] : components) have += (have.empty() ? "" : ", ") + id + " (" + hilorl::kind_name(kind) + ")";
    std::fprintf(stderr, "hilorl-conformance: --check: none of the selected checks applies to the components of %s: %s\n",
                 opt.plugin.c_str(), have.c_str());
    return 2;
  }
  for (const auto& [check, id] : plan) {
    Options o = opt;
    o.component = id == "library" ? "" : id;
    auto args = forward_args(o);
    args.insert(args.end(), {"--component", o.component.empty() ? std::string("-") : o.component, "--run-check", check->name});
    Result r = classify(spawn(args, timeout), timeout);
    r.check = check->name;
    r.component = id;
    r.randomised = is_randomised(check->name);
    results.push_back(r);
    print_result(r);
  }

  size_t counts[6] = {0, 0, 0, 0, 0, 0};
  for (const auto& r : results) ++counts[static_cast<int>(r.status)];
  bool ok = counts[static_cast<int>(Status::Fail)] + counts[static_cast<int>(Status::Crash)] +
                counts[static_cast<int>(Status::Timeout)] == 0;
  if (as_json) {
    // One result per line keeps the output greppable as well as parseable.
    std::printf("{\"plugin\": %s, \"description\": %s, \"seed\": %llu, \"ok\": %s,\n \"results\": [\n",
                json(opt.plugin).dump().c_str(), json(plugin_desc).dump().c_str(),
                static_cast<unsigned long long>(opt.seed), ok ? "true" : "false");
    for (size_t i = 0; i < results.size(); ++i) {
      const Result& r = results[i];
      json j = {{"check", r.check}, {"component", r.component}, {"status", status_name(r.status)},
                {"reason", r.reason}, {"seconds", std::round(r.seconds * 1000) / 1000}};
      if (r.randomised) j["seed"] = opt.seed;
      if (!r.output.empty()) j["output"] = r.output;
      std::printf("  %s%s\n", j.dump().c_str(), i + 1 < results.size() ? "," : "");
    }
    json summary;
    for (Status s : {Status::Pass, Status::Fail, Status::Crash, Status::Timeout, Status::Skip, Status::Warn})
      summary[status_name(s)] = counts[static_cast<int>(s)];
    std::printf(" ],\n \"summary\": %s}\n", summary.dump().c_str());
  } else {
    std::printf("summary: %zu pass, %zu fail, %zu crash, %zu timeout, %zu skip, %zu warn -> %s\n", counts[0], counts[1],
                counts[2], counts[3], counts[4], counts[5], ok ? "CONFORMS" : "DOES NOT CONFORM");
  }
  if (!junit.empty()) {
    try {
      write_junit(junit, opt.plugin, results);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hilorl-conformance: %s\n", e.what());
      return 2;
    }
  }
  return ok ? 0 : 1;
}
