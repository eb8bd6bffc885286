// hilorl._hilorl: the Python module's compiled part, over the embedding API (hilorl/hilorl.h) only.
// One runtime per process; environments, a thread pool of environments, predicate generators,
// trainers, and predicate generators written in Python registered as in-process plugins.
// Every call into the runtime that can take long releases the GIL; every call back into Python
// (a Python predicate, a progress callback) takes it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "hilorl/hilorl.h"

namespace py = pybind11;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// ---------------------------------------------------------------------------------- errors

// hilorl.Error and one subclass per status, created in init_errors (the subclasses also derive
// from the matching builtin: an unknown id is a ValueError, an unsupported call a
// NotImplementedError).
PyObject* g_errors[8] = {nullptr};

const char* status_name(hlr_status s) {
  static const char* names[] = {"ok", "invalid_argument", "buffer_too_small", "unsupported",
                                "state", "corrupt", "numeric", "internal"};
  return s >= 0 && s < 8 ? names[s] : "internal";
}

[[noreturn]] void raise(hlr_status st, const std::string& message) {
  PyObject* type = g_errors[st > 0 && st < 8 ? st : HLR_ERR_INTERNAL];
  // A plugin's message may not be valid UTF-8: replaced, never a second error.
  py::object text = py::reinterpret_steal<py::object>(
      PyUnicode_DecodeUTF8(message.data(), static_cast<Py_ssize_t>(message.size()), "replace"));
  if (!text) throw py::error_already_set();
  py::object exc = py::reinterpret_steal<py::object>(PyObject_CallOneArg(type, text.ptr()));
  if (!exc) throw py::error_already_set();
  PyObject_SetAttrString(exc.ptr(), "status", py::int_(st).ptr());
  PyObject_SetAttrString(exc.ptr(), "status_name", py::str(status_name(st)).ptr());
  PyErr_SetObject(type, exc.ptr());
  throw py::error_already_set();
}

void init_errors(py::module_& m) {
  auto make = [&](const char* name, PyObject* bases, const char* doc) {
    std::string full = std::string("hilorl.") + name;
    PyObject* t = PyErr_NewExceptionWithDoc(full.c_str(), doc, bases, nullptr);
    if (!t) throw py::error_already_set();
    m.add_object(name, py::reinterpret_borrow<py::object>(t));
    return t;
  };
  PyObject* base = make("Error", PyExc_RuntimeError,
                        "A failure of the hilorl runtime: the message names what failed and where; "
                        "`status` is the runtime's status code and `status_name` its name.");
  auto both = [&](PyObject* builtin) { return PyTuple_Pack(2, base, builtin); };
  g_errors[HLR_ERR_INVALID_ARGUMENT] = make("InvalidArgumentError", both(PyExc_ValueError), "A bad value: an id, a config key, an action's shape.");
  g_errors[HLR_ERR_BUFFER_TOO_SMALL] = make("BufferTooSmallError", base, "A buffer too small (not raised by the package).");
  g_errors[HLR_ERR_UNSUPPORTED] = make("UnsupportedError", both(PyExc_NotImplementedError), "A capability the component does not have.");
  g_errors[HLR_ERR_STATE] = make("StateError", base, "A call in the wrong state, e.g. step after the episode ended.");
  g_errors[HLR_ERR_CORRUPT] = make("CorruptError", both(PyExc_ValueError), "A saved state that is truncated, corrupted or foreign.");
  g_errors[HLR_ERR_NUMERIC] = make("NumericError", both(PyExc_ValueError), "A NaN or infinity where a finite number is required.");
  g_errors[HLR_ERR_INTERNAL] = make("InternalError", base, "Any other failure, e.g. inside a plugin.");
  g_errors[0] = base;
}

// --------------------------------------------------------------------------------- runtime

// The process's runtime. Never destroyed: plugins and Python predicate generators live until the
// process ends, and no Python object has to outlive the interpreter's finalisation.
hilorl_runtime* g_rt = nullptr;

hilorl_runtime* rt() {
  if (!g_rt) {
    g_rt = hilorl_runtime_create();
    if (!g_rt) throw std::bad_alloc();
    if (hilorl_runtime_load_search_path(g_rt) != HLR_OK)
      raise(hilorl_runtime_last_status(g_rt), hilorl_runtime_last_error(g_rt));
  }
  return g_rt;
}

void check_rt(hlr_status st) {
  if (st != HLR_OK) raise(st, hilorl_runtime_last_error(g_rt));
}

py::object json_loads(const char* text) { return py::module_::import("json").attr("loads")(text); }
std::string json_dumps(const py::handle& obj) { return py::module_::import("json").attr("dumps")(obj).cast<std::string>(); }

py::dict component_dict(const hilorl_component_info& c) {
  static const char* kinds[] = {"unknown", "env", "predicates", "policy", "planner"};
  py::dict d;
  d["kind"] = kinds[c.kind < 5 ? c.kind : 0];
  d["id"] = c.id;
  d["description"] = c.description;
  d["file"] = c.file;
  d["version"] = c.plugin_version;
  d["default_config"] = json_loads(c.default_config_json);
  d["config_docs"] = json_loads(c.config_docs_json);
  return d;
}

py::list plugins() {
  py::list out;
  const uint32_t n = hilorl_runtime_component_count(rt());
  for (uint32_t i = 0; i < n; ++i) {
    hilorl_component_info c{};
    c.struct_size = sizeof c;
    check_rt(hilorl_runtime_component(g_rt, i, &c));
    out.append(component_dict(c));
  }
  return out;
}

py::dict component(const std::string& id) {
  hilorl_component_info c{};
  c.struct_size = sizeof c;
  check_rt(hilorl_runtime_find_component(rt(), id.c_str(), &c));
  return component_dict(c);
}

// A seed as Gymnasium gives it: None, or an integer in [0, 2**64).
bool parse_seed(const py::object& seed, uint64_t& out) {
  if (seed.is_none()) return false;
  if (PyBool_Check(seed.ptr()) || !PyIndex_Check(seed.ptr()))
    raise(HLR_ERR_INVALID_ARGUMENT, "seed must be None or an integer in [0, 2**64), got " + py::repr(seed).cast<std::string>());
  py::int_ v = py::reinterpret_steal<py::int_>(PyNumber_Index(seed.ptr()));
  unsigned long long s = PyLong_AsUnsignedLongLong(v.ptr());
  if (PyErr_Occurred()) {
    PyErr_Clear();
    raise(HLR_ERR_INVALID_ARGUMENT, "seed must be None or an integer in [0, 2**64), got " + py::repr(seed).cast<std::string>());
  }
  out = s;
  return true;
}

// -------------------------------------------------------------------------------- environment

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += std::to_string(a.shape(i)) + (a.ndim() == 1 || i + 1 < a.ndim() ? "," : "");
  return s + ")";
}

class Env {
 public:
  Env(const std::string& id, const std::string& config_json) : id_(id) {
    h_ = hilorl_env_create(rt(), id.c_str(), config_json.c_str());
    if (!h_) raise(hilorl_runtime_last_status(g_rt), hilorl_runtime_last_error(g_rt));
    obs_dim_ = hilorl_env_space_dim(h_, HILORL_SPACE_OBSERVATION);
    act_dim_ = hilorl_env_space_dim(h_, HILORL_SPACE_ACTION);
    for (uint32_t i = 0; i < hilorl_env_metric_count(h_); ++i) metric_names_.emplace_back(hilorl_env_metric_name(h_, i));
    metrics_.resize(metric_names_.size());
  }
  ~Env() { close(); }
  void close() {
    if (h_) hilorl_env_destroy(h_);
    h_ = nullptr;
  }
  hilorl_env* handle() const {
    if (!h_) raise(HLR_ERR_STATE, id_ + ": the environment is closed");
    return h_;
  }
  void check(hlr_status st) const {
    if (st != HLR_OK) raise(st, hilorl_env_last_error(h_));
  }
  const std::string& id() const { return id_; }
  std::string config() const { return hilorl_env_config(handle()); }
  uint32_t obs_dim() const { return obs_dim_; }
  uint32_t act_dim() const { return act_dim_; }
  uint32_t max_episode_steps() const { return hilorl_env_max_episode_steps(handle()); }
  bool can_render() const { return hilorl_env_capabilities(handle()) & HILORL_ENV_CAN_RENDER; }
  bool can_save() const { return hilorl_env_capabilities(handle()) & HILORL_ENV_CAN_SAVE; }

  py::dict space(uint32_t which) const {
    hilorl_env* h = handle();
    const uint32_t n = hilorl_env_space_dim(h, which);
    Array low(n), high(n);
    check(hilorl_env_space_bounds(h, which, low.mutable_data(), high.mutable_data(), n));
    py::list names, docs;
    for (uint32_t i = 0; i < n; ++i) {
      names.append(hilorl_env_space_name(h, which, i));
      docs.append(hilorl_env_space_doc(h, which, i));
    }
    py::dict d;
    d["low"] = low;
    d["high"] = high;
    d["names"] = names;
    d["docs"] = docs;
    return d;
  }

  py::tuple reset(const py::object& seed) {
    uint64_t s = 0;
    const bool seeded = parse_seed(seed, s);
    Array obs(obs_dim_);
    check(hilorl_env_reset_ex(handle(), seeded ? 0 : HILORL_RESET_UNSEEDED, s, obs.mutable_data(), obs_dim_));
    py::dict info;
    info["seed"] = hilorl_env_episode_seed(h_);
    return py::make_tuple(obs, info);
  }

  py::tuple step(const py::handle& action) {
    Array a = Array::ensure(action);
    if (!a) {
      PyErr_Clear();
      raise(HLR_ERR_INVALID_ARGUMENT, id_ + ": step: the action is not an array of numbers: " + py::repr(action).cast<std::string>());
    }
    if (a.ndim() != 1 || a.shape(0) != act_dim_)
      raise(HLR_ERR_INVALID_ARGUMENT, id_ + ": step: the action has shape " + shape_text(a) + ", expected (" +
                                          std::to_string(act_dim_) + ",)");
    Array obs(obs_dim_);
    double reward = 0;
    uint32_t term = 0, trunc = 0;
    check(hilorl_env_step_ex(handle(), a.data(), act_dim_, obs.mutable_data(), obs_dim_, &reward, &term, &trunc));
    py::dict info;
    // The episode's metrics come with its last step (and any time from metrics()).
    if (term || trunc) info = metrics();
    return py::make_tuple(obs, reward, py::bool_(term != 0), py::bool_(trunc != 0), info);
  }

  py::dict metrics() {
    check(hilorl_env_metrics_ex(handle(), metrics_.data(), static_cast<uint32_t>(metrics_.size())));
    py::dict d;
    for (size_t i = 0; i < metrics_.size(); ++i) d[py::str(metric_names_[i])] = metrics_[i];
    return d;
  }
  const std::vector<std::string>& metric_names() const { return metric_names_; }
  py::object success_metric() const {
    const uint32_t i = hilorl_env_success_metric(handle());
    return i < metric_names_.size() ? py::object(py::str(metric_names_[i])) : py::object(py::none());
  }

  py::list skills() const {
    py::list out;
    hilorl_env* h = handle();
    for (uint32_t i = 0; i < hilorl_env_skill_count(h); ++i) {
      const char *name = nullptr, *desc = nullptr;
      check(hilorl_env_skill(h, i, &name, &desc));
      out.append(py::make_tuple(name, desc));
    }
    return out;
  }

  py::list predicate_hints() const {
    py::list out;
    hilorl_env* h = handle();
    for (uint32_t i = 0; i < hilorl_env_predicate_hint_count(h); ++i) {
      const char *comp = nullptr, *cfg = nullptr;
      check(hilorl_env_predicate_hint(h, i, &comp, &cfg));
      out.append(py::make_tuple(comp, cfg));
    }
    return out;
  }

  std::string render_svg() const {
    hilorl_env* h = handle();
    uint64_t size = 0;
    hlr_status st = hilorl_env_render_svg(h, nullptr, 0, &size);
    if (st != HLR_ERR_BUFFER_TOO_SMALL) check(st);
    std::string out(size, '\0');
    check(hilorl_env_render_svg(h, out.data(), size, &size));
    out.resize(size ? size - 1 : 0);
    return out;
  }

  py::bytes save() const {
    hilorl_env* h = handle();
    uint64_t size = 0;
    hlr_status st = hilorl_env_save(h, nullptr, 0, &size);
    if (st != HLR_ERR_BUFFER_TOO_SMALL) check(st);
    std::string out(size, '\0');
    check(hilorl_env_save(h, reinterpret_cast<uint8_t*>(out.data()), size, &size));
    return py::bytes(out.data(), size);
  }

  void restore(const py::bytes& blob) {
    std::string_view b = blob;
    check(hilorl_env_restore(handle(), reinterpret_cast<const uint8_t*>(b.data()), b.size()));
  }

 private:
  std::string id_;
  hilorl_env* h_ = nullptr;
  uint32_t obs_dim_ = 0, act_dim_ = 0;
  std::vector<std::string> metric_names_;
  std::vector<double> metrics_;
};

// The benchmark's reference: n steps of `env` through the C API alone (a fixed action, a seeded
// reset at each episode end), in seconds, without the GIL.
double time_steps(Env& env, const Array& action, uint64_t n, uint64_t seed) {
  hilorl_env* h = env.handle();
  if (action.ndim() != 1 || action.shape(0) != env.act_dim())
    raise(HLR_ERR_INVALID_ARGUMENT, "time_steps: the action has shape " + shape_text(action));
  std::vector<double> obs(env.obs_dim());
  const double* a = action.data();
  const uint32_t od = env.obs_dim(), ad = env.act_dim();
  hlr_status st = HLR_OK;
  std::chrono::duration<double> took{};
  {
    py::gil_scoped_release nogil;
    const auto start = std::chrono::steady_clock::now();
    st = hilorl_env_reset_ex(h, 0, seed, obs.data(), od);
    for (uint64_t i = 0; i < n && st == HLR_OK; ++i) {
      uint32_t te = 0, tr = 0;
      st = hilorl_env_step_ex(h, a, ad, obs.data(), od, nullptr, &te, &tr);
      if (st == HLR_OK && (te || tr)) st = hilorl_env_reset_ex(h, 0, ++seed, obs.data(), od);
    }
    took = std::chrono::steady_clock::now() - start;
  }
  env.check(st);
  return took.count();
}

// ------------------------------------------------------------------------------ vector pool

// N environments stepped by a fixed set of threads (EnvPool's model): one call steps every
// environment and writes numpy batches; the GIL is released while
// the threads run. Gymnasium 1.x's next-step autoreset: the step after an episode ended resets
// that environment (unseeded, from its own stream) instead of stepping it, with reward 0 and
// terminated = truncated = False.
class VectorEnv {
 public:
  VectorEnv(const std::string& id, const std::string& config_json, uint32_t num_envs, uint32_t num_threads) : id_(id) {
    if (num_envs == 0) raise(HLR_ERR_INVALID_ARGUMENT, "VectorEnv: num_envs must be at least 1");
    if (num_threads == 0) raise(HLR_ERR_INVALID_ARGUMENT, "VectorEnv: num_threads must be at least 1");
    num_threads = std::min(num_threads, num_envs);
    for (uint32_t i = 0; i < num_envs; ++i) {
      hilorl_env* h = hilorl_env_create(rt(), id.c_str(), config_json.c_str());
      if (!h) {
        const hlr_status st = hilorl_runtime_last_status(g_rt);
        const std::string msg = hilorl_runtime_last_error(g_rt);
        destroy_envs();
        raise(st, msg);
      }
      envs_.push_back(h);
    }
    obs_dim_ = hilorl_env_space_dim(envs_[0], HILORL_SPACE_OBSERVATION);
    act_dim_ = hilorl_env_space_dim(envs_[0], HILORL_SPACE_ACTION);
    metric_count_ = hilorl_env_metric_count(envs_[0]);
    for (uint32_t i = 0; i < metric_count_; ++i) metric_names_.emplace_back(hilorl_env_metric_name(envs_[0], i));
    needs_reset_.assign(num_envs, 0);
    status_.assign(num_envs, HLR_OK);
    ended_.assign(num_envs, 0);
    metrics_.assign(size_t(num_envs) * metric_count_, 0.0);
    for (uint32_t t = 1; t < num_threads; ++t) threads_.emplace_back([this] { worker(); });
    num_threads_ = num_threads;
  }
  ~VectorEnv() { close(); }

  void close() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      quit_ = true;
    }
    cv_.notify_all();
    for (auto& t : threads_) t.join();
    threads_.clear();
    destroy_envs();
  }

  uint32_t num_envs() const { return static_cast<uint32_t>(envs_.size()); }
  uint32_t num_threads() const { return num_threads_; }
  const std::vector<std::string>& metric_names() const { return metric_names_; }

  // seed: None (every environment unseeded), an integer s (environment i gets s + i) or a list.
  py::tuple reset(const py::object& seed) {
    live();
    const size_t n = envs_.size();
    std::vector<uint64_t> seeds(n, 0);
    bool seeded = false;
    if (py::isinstance<py::list>(seed) || py::isinstance<py::tuple>(seed)) {
      py::sequence s = seed;
      if (s.size() != n)
        raise(HLR_ERR_INVALID_ARGUMENT, "VectorEnv.reset: " + std::to_string(s.size()) + " seeds for " + std::to_string(n) + " environments");
      for (size_t i = 0; i < n; ++i)
        if (!parse_seed(s[i], seeds[i])) raise(HLR_ERR_INVALID_ARGUMENT, "VectorEnv.reset: seed " + std::to_string(i) + " is None");
      seeded = true;
    } else if (parse_seed(seed, seeds[0])) {
      for (size_t i = 1; i < n; ++i) seeds[i] = seeds[0] + i;
      seeded = true;
    }
    py::array_t<double> obs({py::ssize_t(n), py::ssize_t(obs_dim_)});
    job_ = Job{};
    job_.reset = true;
    job_.seeded = seeded;
    job_.seeds = seeds.data();
    job_.obs = obs.mutable_data();
    run();
    py::array_t<uint64_t> used(n);
    for (size_t i = 0; i < n; ++i) {
      used.mutable_data()[i] = hilorl_env_episode_seed(envs_[i]);
      needs_reset_[i] = 0;
    }
    py::dict info;
    info["seed"] = used;
    return py::make_tuple(obs, info);
  }

  py::tuple step(const py::handle& actions) {
    live();
    const size_t n = envs_.size();
    Array a = Array::ensure(actions);
    if (!a) {
      PyErr_Clear();
      raise(HLR_ERR_INVALID_ARGUMENT, id_ + ": VectorEnv.step: the actions are not an array of numbers");
    }
    if (a.ndim() != 2 || size_t(a.shape(0)) != n || a.shape(1) != act_dim_)
      raise(HLR_ERR_INVALID_ARGUMENT, id_ + ": VectorEnv.step: the actions have shape " + shape_text(a) + ", expected (" +
                                          std::to_string(n) + ", " + std::to_string(act_dim_) + ")");
    // Refused before any environment moves, so a bad batch leaves every episode as it was.
    for (size_t j = 0; j < n * act_dim_; ++j)
      if (!std::isfinite(a.data()[j]))
        raise(HLR_ERR_NUMERIC, id_ + ": VectorEnv.step: action[" + std::to_string(j / act_dim_) + "][" + std::to_string(j % act_dim_) +
                                   " (" + hilorl_env_space_name(envs_[0], HILORL_SPACE_ACTION, uint32_t(j % act_dim_)) + ")] is " +
                                   (std::isnan(a.data()[j]) ? "NaN" : "infinite") + ", not a finite number");
    py::array_t<double> obs({py::ssize_t(n), py::ssize_t(obs_dim_)});
    py::array_t<double> rew(n);
    py::array_t<bool> term(n), trunc(n);
    job_ = Job{};
    job_.actions = a.data();
    job_.obs = obs.mutable_data();
    job_.reward = rew.mutable_data();
    job_.terminated = term.mutable_data();
    job_.truncated = trunc.mutable_data();
    run();
    // Gymnasium's vector info: per metric an array and its "_name" mask of the environments whose
    // episode ended at this step.
    py::dict info;
    bool any = false;
    for (size_t i = 0; i < n; ++i) any = any || ended_[i];
    if (any) {
      py::array_t<bool> mask(n);
      for (size_t i = 0; i < n; ++i) mask.mutable_data()[i] = ended_[i] != 0;
      for (uint32_t k = 0; k < metric_count_; ++k) {
        py::array_t<double> v(n);
        for (size_t i = 0; i < n; ++i) v.mutable_data()[i] = ended_[i] ? metrics_[i * metric_count_ + k] : 0.0;
        info[py::str(metric_names_[k])] = v;
        info[py::str("_" + metric_names_[k])] = mask;
      }
    }
    return py::make_tuple(obs, rew, term, trunc, info);
  }

  py::dict space(uint32_t which) const {
    live();
    const uint32_t d = hilorl_env_space_dim(envs_[0], which);
    Array low(d), high(d);
    if (hilorl_env_space_bounds(envs_[0], which, low.mutable_data(), high.mutable_data(), d) != HLR_OK)
      raise(HLR_ERR_INTERNAL, hilorl_env_last_error(envs_[0]));
    py::list names;
    for (uint32_t i = 0; i < d; ++i) names.append(hilorl_env_space_name(envs_[0], which, i));
    py::dict out;
    out["low"] = low;
    out["high"] = high;
    out["names"] = names;
    return out;
  }

 private:
  struct Job {
    bool reset = false, seeded = false;
    const uint64_t* seeds = nullptr;
    const double* actions = nullptr;
    double* obs = nullptr;
    double* reward = nullptr;
    bool* terminated = nullptr;
    bool* truncated = nullptr;
  };

  void live() const {
    if (envs_.empty()) raise(HLR_ERR_STATE, id_ + ": the VectorEnv is closed");
  }

  void destroy_envs() {
    for (hilorl_env* h : envs_) hilorl_env_destroy(h);
    envs_.clear();
  }

  // Each thread takes the next environment not yet taken, so a thread the OS preempts (or one
  // whose environments reset) holds up only the environment it is in. Every environment is
  // independent, so the order does not change any number.
  void work() {
    const size_t n = envs_.size();
    for (size_t i = next_.fetch_add(1); i < n; i = next_.fetch_add(1)) {
      hilorl_env* h = envs_[i];
      double* obs = job_.obs + i * obs_dim_;
      hlr_status st;
      ended_[i] = 0;
      if (job_.reset || needs_reset_[i]) {
        const bool seeded = job_.reset && job_.seeded;
        st = hilorl_env_reset_ex(h, seeded ? 0 : HILORL_RESET_UNSEEDED, seeded ? job_.seeds[i] : 0, obs, obs_dim_);
        if (!job_.reset) {
          job_.reward[i] = 0.0;
          job_.terminated[i] = job_.truncated[i] = false;
          needs_reset_[i] = 0;
        }
      } else {
        double r = 0;
        uint32_t te = 0, tr = 0;
        st = hilorl_env_step_ex(h, job_.actions + i * act_dim_, act_dim_, obs, obs_dim_, &r, &te, &tr);
        job_.reward[i] = r;
        job_.terminated[i] = te != 0;
        job_.truncated[i] = tr != 0;
        if (st == HLR_OK && (te || tr)) {
          needs_reset_[i] = 1;
          ended_[i] = 1;
          st = hilorl_env_metrics_ex(h, metrics_.data() + i * metric_count_, metric_count_);
        }
      }
      status_[i] = st;
    }
  }

  void worker() {
    uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [&] { return quit_ || generation_ != seen; });
        if (quit_) return;
        seen = generation_;
      }
      work();
      if (pending_.fetch_sub(1) == 1) {
        std::lock_guard<std::mutex> lock(mu_);
        done_cv_.notify_one();
      }
    }
  }

  // Run job_ on every thread (this one too), without the GIL; then raise the first
  // environment's error, if any.
  void run() {
    {
      py::gil_scoped_release nogil;
      pending_ = num_threads_ - 1;
      next_ = 0;
      if (num_threads_ > 1) {
        {
          std::lock_guard<std::mutex> lock(mu_);
          ++generation_;
        }
        cv_.notify_all();
      }
      work();
      if (num_threads_ > 1) {
        std::unique_lock<std::mutex> lock(mu_);
        done_cv_.wait(lock, [&] { return pending_.load() == 0; });
      }
    }
    for (size_t i = 0; i < envs_.size(); ++i)
      if (status_[i] != HLR_OK)
        raise(status_[i], "VectorEnv environment " + std::to_string(i) + ": " + hilorl_env_last_error(envs_[i]));
  }

  std::string id_;
  std::vector<hilorl_env*> envs_;
  uint32_t obs_dim_ = 0, act_dim_ = 0, metric_count_ = 0, num_threads_ = 1;
  std::vector<std::string> metric_names_;
  std::vector<uint8_t> needs_reset_, ended_;
  std::vector<hlr_status> status_;
  std::vector<double> metrics_;
  Job job_;
  std::vector<std::thread> threads_;
  std::mutex mu_;
  std::condition_variable cv_, done_cv_;
  uint64_t generation_ = 0;
  std::atomic<uint32_t> pending_{0};
  std::atomic<size_t> next_{0};
  bool quit_ = false;
};

// ------------------------------------------------------------------------ predicate generators

class Predicates {
 public:
  Predicates(const std::string& id, const std::string& config, const Env& env) {
    h_ = hilorl_predicates_create(rt(), id.c_str(), config.c_str(), env.handle());
    if (!h_) raise(hilorl_runtime_last_status(g_rt), hilorl_runtime_last_error(g_rt));
    obs_dim_ = env.obs_dim();
  }
  ~Predicates() {
    if (h_) hilorl_predicates_destroy(h_);
  }
  uint32_t count() const { return hilorl_predicates_count(h_); }
  py::tuple describe(uint32_t i) const {
    const char *id = nullptr, *text = nullptr;
    check(hilorl_predicates_describe(h_, i, &id, &text));
    return py::make_tuple(id, text);
  }
  // obs: (dim,) or (batch, dim); the result has the same leading shape with count() columns.
  py::array_t<double> evaluate(const py::handle& obs_in) {
    Array obs = Array::ensure(obs_in);
    if (!obs) {
      PyErr_Clear();
      raise(HLR_ERR_INVALID_ARGUMENT, "Predicates.evaluate: the observation is not an array of numbers");
    }
    const bool single = obs.ndim() == 1;
    if ((obs.ndim() != 1 && obs.ndim() != 2) || obs.shape(obs.ndim() - 1) != obs_dim_)
      raise(HLR_ERR_INVALID_ARGUMENT, "Predicates.evaluate: the observation has shape " + shape_text(obs) + ", expected (" +
                                          std::to_string(obs_dim_) + ",) or (batch, " + std::to_string(obs_dim_) + ")");
    const uint32_t batch = single ? 1 : static_cast<uint32_t>(obs.shape(0));
    const uint32_t n = count();
    py::array_t<double> out = single ? py::array_t<double>(n) : py::array_t<double>({py::ssize_t(batch), py::ssize_t(n)});
    hlr_status st;
    {
      py::gil_scoped_release nogil;  // the generator may itself be written in Python
      st = hilorl_predicates_evaluate(h_, batch, obs.data(), uint64_t(batch) * obs_dim_, out.mutable_data(), uint64_t(batch) * n);
    }
    check(st);
    return out;
  }

 private:
  void check(hlr_status st) const {
    if (st != HLR_OK) raise(st, hilorl_predicates_last_error(h_));
  }
  hilorl_predicates* h_ = nullptr;
  uint32_t obs_dim_ = 0;
};

// ----------------------------------------------------------- predicate generators in Python

// One registered Python class: the plugin entry the runtime sees, and the class it instantiates.
struct PyPlugin {
  std::string id, description, defaults, docs, name;
  PyObject* cls = nullptr;  // a strong reference, never released (the runtime lives until exit)
  hlr_predicates_api api{};
  hlr_component component{};
  const char* docs_table[1] = {nullptr};
  hlr_plugin entry{};
};

// One instance: the Python object and what describe() hands out.
struct PyPredicates {
  PyObject* obj = nullptr;
  std::string error;
  uint32_t count = 0, obs_dim = 0;
  std::vector<std::string> ids, texts;
  std::vector<std::vector<uint32_t>> sources;
};

// The Python error being handled as text ("ValueError: ...") for a plugin's last_error.
std::string python_error(py::error_already_set& e) {
  std::string what = e.what();
  e.restore();
  PyErr_Clear();
  return what;
}

template <class F>
hlr_status py_call(PyPredicates* p, const char* what, F&& fn) {
  py::gil_scoped_acquire gil;
  try {
    fn();
    return HLR_OK;
  } catch (py::error_already_set& e) {
    p->error = std::string(what) + ": " + python_error(e);
  } catch (const std::exception& e) {
    p->error = std::string(what) + ": " + e.what();
  }
  return HLR_ERR_INTERNAL;
}

void py_destroy(void* self) {
  auto* p = static_cast<PyPredicates*>(self);
  {
    py::gil_scoped_acquire gil;
    Py_XDECREF(p->obj);
  }
  delete p;
}

const char* py_last_error(void* self) { return static_cast<PyPredicates*>(self)->error.c_str(); }

hlr_status py_bind(void* self, const hlr_box* box) {
  auto* p = static_cast<PyPredicates*>(self);
  return py_call(p, "bind", [&] {
    py::object inst = py::reinterpret_borrow<py::object>(p->obj);
    p->obs_dim = box->dim;
    if (py::hasattr(inst, "bind")) {
      Array low(box->dim), high(box->dim);
      std::memcpy(low.mutable_data(), box->low, sizeof(double) * box->dim);
      std::memcpy(high.mutable_data(), box->high, sizeof(double) * box->dim);
      py::list names;
      for (uint32_t i = 0; i < box->dim; ++i) names.append(box->names[i]);
      py::object space = py::module_::import("hilorl.spaces").attr("box")(low, high, names);
      inst.attr("bind")(space);
    }
    const long n = inst.attr("count")().cast<long>();
    if (n < 0) throw std::runtime_error("count() returned " + std::to_string(n));
    p->count = static_cast<uint32_t>(n);
    for (uint32_t i = 0; i < p->count; ++i) {
      // describe(i): a text, or (id, text), or (id, text, sources).
      py::object d = inst.attr("describe")(i);
      std::string id, text;
      std::vector<uint32_t> src;
      if (py::isinstance<py::str>(d)) {
        text = d.cast<std::string>();
        id = text;
      } else {
        py::sequence s = d;
        if (s.size() < 2 || s.size() > 3) throw std::runtime_error("describe(" + std::to_string(i) + ") must return a text, (id, text) or (id, text, sources)");
        id = py::str(s[0]).cast<std::string>();
        text = py::str(s[1]).cast<std::string>();
        if (s.size() == 3)
          for (auto v : py::sequence(s[2])) src.push_back(v.cast<uint32_t>());
      }
      p->ids.push_back(id);
      p->texts.push_back(text);
      p->sources.push_back(src);
    }
  });
}

uint32_t py_count(void* self) { return static_cast<PyPredicates*>(self)->count; }

hlr_status py_describe(void* self, uint32_t i, hlr_predicate_info* out) {
  auto* p = static_cast<PyPredicates*>(self);
  if (i >= p->count) {
    p->error = "describe: index " + std::to_string(i) + " is out of range (" + std::to_string(p->count) + " predicates)";
    return HLR_ERR_INVALID_ARGUMENT;
  }
  hlr_predicate_info info{sizeof(hlr_predicate_info), p->ids[i].c_str(), p->texts[i].c_str(),
                          static_cast<uint32_t>(p->sources[i].size()), p->sources[i].data()};
  const uint32_t n = out->struct_size && out->struct_size < sizeof info ? out->struct_size : sizeof info;
  std::memcpy(out, &info, n);
  out->struct_size = n;
  return HLR_OK;
}

hlr_status py_evaluate(void* self, uint32_t batch, const double* obs, double* out) {
  auto* p = static_cast<PyPredicates*>(self);
  return py_call(p, "evaluate", [&] {
    // A copy: the class may keep the array, and the runtime reuses its buffer.
    py::array_t<double> batch_obs({py::ssize_t(batch), py::ssize_t(p->obs_dim)}, obs);
    py::object r = py::reinterpret_borrow<py::object>(p->obj).attr("evaluate")(batch_obs);
    Array a = Array::ensure(r);
    if (!a) throw std::runtime_error("evaluate returned " + py::repr(r).cast<std::string>() + ", not an array of numbers");
    if (a.size() != py::ssize_t(batch) * p->count)
      throw std::runtime_error("evaluate returned shape " + shape_text(a) + " for a batch of " + std::to_string(batch) +
                               " and " + std::to_string(p->count) + " predicates (expected (" + std::to_string(batch) + ", " +
                               std::to_string(p->count) + "))");
    std::memcpy(out, a.data(), sizeof(double) * a.size());
  });
}

// create gets no context pointer, so each registered class gets its own create function: a fixed
// table of trampolines indexes the registered plugins.
constexpr int kMaxPyPlugins = 32;
std::vector<PyPlugin*> g_py_plugins;

template <int K>
hlr_status create_k(const char* config_json, const hlr_host*, void** self, char* error, uint32_t cap) {
  PyPlugin* plugin = g_py_plugins[K];
  auto* p = new PyPredicates();
  const hlr_status st = py_call(p, "create", [&] {
    py::dict kwargs = json_loads(config_json);
    p->obj = PyObject_Call(plugin->cls, py::tuple().ptr(), kwargs.ptr());
    if (!p->obj) throw py::error_already_set();
  });
  if (st != HLR_OK) {
    std::snprintf(error, cap, "%s: %s", plugin->id.c_str(), p->error.c_str());
    delete p;
    *self = nullptr;
    return st;
  }
  *self = p;
  return HLR_OK;
}

template <int... K>
constexpr std::array<hlr_create_fn, sizeof...(K)> create_table(std::integer_sequence<int, K...>) {
  return {&create_k<K>...};
}
constexpr auto kCreate = create_table(std::make_integer_sequence<int, kMaxPyPlugins>{});

void register_predicates(const std::string& id, py::object cls, const std::string& description, py::object defaults,
                         py::object docs) {
  rt();
  if (g_py_plugins.size() >= kMaxPyPlugins)
    raise(HLR_ERR_INVALID_ARGUMENT, "register_predicates: at most " + std::to_string(kMaxPyPlugins) + " Python components per process");
  for (const char* m : {"count", "describe", "evaluate"})
    if (!py::hasattr(cls, m))
      raise(HLR_ERR_INVALID_ARGUMENT, "register_predicates('" + id + "'): the class has no method '" + m +
                                          "' (a predicate generator needs count(), describe(i) and evaluate(obs_batch))");
  auto* p = new PyPlugin();
  p->id = id;
  p->description = description;
  p->defaults = defaults.is_none() ? "{}" : json_dumps(defaults);
  p->docs = docs.is_none() ? "" : json_dumps(docs);
  p->name = "python:" + id;
  p->cls = cls.inc_ref().ptr();
  p->api = {sizeof(hlr_predicates_api), &py_destroy, &py_last_error, &py_bind, &py_count, &py_describe, &py_evaluate};
  p->component = {sizeof(hlr_component), HLR_KIND_PREDICATES, p->id.c_str(), p->description.c_str(), p->defaults.c_str(),
                  kCreate[g_py_plugins.size()], &p->api};
  p->docs_table[0] = p->docs.empty() ? nullptr : p->docs.c_str();
  p->entry.struct_size = sizeof(hlr_plugin);
  p->entry.abi = HLR_ABI_VERSION_INIT;
  p->entry.name = p->name.c_str();
  p->entry.version = "python";
  p->entry.component_count = 1;
  p->entry.components = &p->component;
  p->entry.config_docs = p->docs_table;
  g_py_plugins.push_back(p);
  const hlr_status st = hilorl_runtime_register_plugin(g_rt, &p->entry, p->name.c_str());
  if (st != HLR_OK) {
    g_py_plugins.pop_back();  // never used by the runtime: its slot and class are free again
    cls.dec_ref();
    const std::string msg = hilorl_runtime_last_error(g_rt);
    delete p;
    raise(st, msg);
  }
}

// ---------------------------------------------------------------------------------- trainer

struct Trainer {
  hilorl_trainer* h = nullptr;
  py::object progress;
  py::object pending;  // an exception raised by the progress callback, re-raised after the run

  ~Trainer() {
    if (h) {
      py::gil_scoped_release nogil;
      hilorl_trainer_destroy(h);
    }
  }
  void check(hlr_status st) {
    if (st != HLR_OK) raise(st, hilorl_trainer_last_error(h));
  }
  py::object result() { return json_loads(hilorl_trainer_result_json(h)); }

  static void on_progress(void* user, const char* stage, uint32_t epoch, uint32_t epochs, uint64_t steps, double success) {
    auto* t = static_cast<Trainer*>(user);
    py::gil_scoped_acquire gil;
    if (!t->pending.is_none()) return;
    try {
      // Ctrl-C while training: Python's handler runs here and the run stops at the next episode.
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (!t->progress.is_none()) t->progress(stage, epoch, epochs, steps, success);
    } catch (py::error_already_set& e) {
      t->pending = e.value();
      hilorl_trainer_interrupt(t->h);
    }
  }

  py::object run() {
    pending = py::none();
    check(hilorl_trainer_set_progress(h, &Trainer::on_progress, this));
    hlr_status st;
    {
      py::gil_scoped_release nogil;
      st = hilorl_trainer_run(h);
    }
    if (!pending.is_none()) {
      py::object e = pending;
      pending = py::none();
      PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(e.ptr())), e.ptr());
      throw py::error_already_set();
    }
    check(st);
    return result();
  }
  py::object evaluate(uint32_t episodes) {
    hlr_status st;
    {
      py::gil_scoped_release nogil;
      st = hilorl_trainer_evaluate(h, episodes);
    }
    check(st);
    return result();
  }
  py::object synthesise(uint32_t traces, uint32_t replay, const std::string& out_dir) {
    hlr_status st;
    {
      py::gil_scoped_release nogil;
      st = hilorl_trainer_synthesise(h, traces, replay, out_dir.empty() ? nullptr : out_dir.c_str());
    }
    check(st);
    return result();
  }
  std::string report(uint32_t frames) {
    hlr_status st;
    {
      py::gil_scoped_release nogil;
      st = hilorl_trainer_report(h, frames);
    }
    check(st);
    return result()["report"].cast<std::string>();
  }
};

std::unique_ptr<Trainer> trainer_create(py::object env_id, const std::string& config_json, const std::string& out_dir,
                                        uint32_t flags, py::object progress) {
  auto t = std::make_unique<Trainer>();
  std::string env = env_id.is_none() ? "" : env_id.cast<std::string>();
  t->h = hilorl_trainer_create(rt(), env.empty() ? nullptr : env.c_str(), config_json.c_str(), out_dir.c_str(), flags);
  if (!t->h) raise(hilorl_runtime_last_status(g_rt), hilorl_runtime_last_error(g_rt));
  t->progress = progress;
  t->pending = py::none();
  return t;
}

std::unique_ptr<Trainer> trainer_open(const std::string& dir) {
  auto t = std::make_unique<Trainer>();
  {
    py::gil_scoped_release nogil;
    t->h = hilorl_trainer_open(rt(), dir.c_str());
  }
  if (!t->h) raise(hilorl_runtime_last_status(g_rt), hilorl_runtime_last_error(g_rt));
  t->progress = py::none();
  t->pending = py::none();
  return t;
}

}  // namespace

PYBIND11_MODULE(_hilorl, m) {
  m.doc() = "The compiled part of the hilorl package (use `import hilorl`).";
  init_errors(m);
  m.def("version", [] { return std::string(hilorl_version()); });
  m.def("plugins", &plugins);
  m.def("component", &component, py::arg("id"));
  m.def("skipped", [] {
    py::list out;
    for (uint32_t i = 0; i < hilorl_runtime_skipped_count(rt()); ++i) {
      const char *path = nullptr, *reason = nullptr;
      check_rt(hilorl_runtime_skipped(g_rt, i, &path, &reason));
      out.append(py::make_tuple(path, reason));
    }
    return out;
  });
  m.def("load_plugin", [](const std::string& path) { check_rt(hilorl_runtime_load_plugin(rt(), path.c_str())); });
  m.def("check_component", [](const std::string& id, const std::string& options_json) {
    hlr_status st;
    rt();
    {
      py::gil_scoped_release nogil;  // the checks call the component, which may be written in Python
      st = hilorl_runtime_check_component(g_rt, id.c_str(), options_json.c_str());
    }
    check_rt(st);
    return json_loads(hilorl_runtime_result_json(g_rt));
  });
  m.def("time_steps", &time_steps, py::arg("env"), py::arg("action"), py::arg("n"), py::arg("seed") = 0);
  m.def("set_output_checks", [](bool on) { hilorl_set_output_checks(on ? 1 : 0); });
  m.def("register_predicates", &register_predicates, py::arg("id"), py::arg("cls"), py::arg("description"),
        py::arg("default_config"), py::arg("config_docs"));

  py::class_<Env>(m, "Env")
      .def(py::init<const std::string&, const std::string&>())
      .def_property_readonly("id", &Env::id)
      .def_property_readonly("config_json", &Env::config)
      .def_property_readonly("max_episode_steps", &Env::max_episode_steps)
      .def_property_readonly("can_render", &Env::can_render)
      .def_property_readonly("can_save", &Env::can_save)
      .def_property_readonly("metric_names", &Env::metric_names)
      .def_property_readonly("success_metric", &Env::success_metric)
      .def("space", &Env::space)
      .def("reset", &Env::reset, py::arg("seed") = py::none())
      .def("step", &Env::step)
      .def("metrics", &Env::metrics)
      .def("skills", &Env::skills)
      .def("predicate_hints", &Env::predicate_hints)
      .def("render_svg", &Env::render_svg)
      .def("save", &Env::save)
      .def("restore", &Env::restore)
      .def("close", &Env::close);

  py::class_<VectorEnv>(m, "VectorEnv")
      .def(py::init<const std::string&, const std::string&, uint32_t, uint32_t>())
      .def_property_readonly("num_envs", &VectorEnv::num_envs)
      .def_property_readonly("num_threads", &VectorEnv::num_threads)
      .def_property_readonly("metric_names", &VectorEnv::metric_names)
      .def("space", &VectorEnv::space)
      .def("reset", &VectorEnv::reset, py::arg("seed") = py::none())
      .def("step", &VectorEnv::step)
      .def("close", &VectorEnv::close);

  py::class_<Predicates>(m, "Predicates")
      .def(py::init<const std::string&, const std::string&, const Env&>())
      .def("count", &Predicates::count)
      .def("describe", &Predicates::describe)
      .def("evaluate", &Predicates::evaluate);

  py::class_<Trainer>(m, "Trainer")
      .def_static("create", &trainer_create)
      .def_static("open", &trainer_open)
      .def_property_readonly("config_json", [](const Trainer& t) { return std::string(hilorl_trainer_config_json(t.h)); })
      .def_property_readonly("out_dir", [](const Trainer& t) { return std::string(hilorl_trainer_out_dir(t.h)); })
      .def("run", &Trainer::run)
      .def("evaluate", &Trainer::evaluate)
      .def("synthesise", &Trainer::synthesise)
      .def("report", &Trainer::report);
  m.attr("NO_JOINT") = HILORL_TRAIN_NO_JOINT;
  m.attr("FLAT") = HILORL_TRAIN_FLAT;
  m.attr("RESUME") = HILORL_TRAIN_RESUME;
}
