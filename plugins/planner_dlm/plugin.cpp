// planner.dlm: the Differentiable Logic Machine planner behind the planner ABI: config, the
// temperature / noise / dropout schedule, input checks, explain and save / load. The model and
// its backward pass are in dlm_model.cpp, the extraction in explain.cpp.
//
// Config (every key; the defaults are kDefaults below):
//   depth               logic layers D. The paper uses 7 for highway and 3 for Fetch: highway
//                       runs set {"depth": 7}.
//   width               predicates K per layer, a multiple of 4 (AND, OR, AND-NOT, OR-NOT).
//   breadth             the paper's DLM breadth B: computing units for arities 0 .. B-1. Over
//                       nullary (propositional) inputs there are no objects, so units of arity
//                       >= 1 have no groundings and only the arity-0 unit computes; the key is
//                       accepted (1 .. 3) so the paper's settings load, and changes nothing.
//   residual            concatenate each layer's input to its output.
//   temperature         softmax temperature tau at the start of the schedule.
//   noise               Gumbel scale sigma at the start.
//   dropout             dropout probability on the selection weights at the start.
//   temperature_decay, noise_decay, dropout_decay
//                       per-epoch factors once an epoch has succeeded.
//   temperature_min     the schedule's floor for tau.
//   restart_at_min      true: tau at or below temperature_min means the run failed, and the
//                       schedule restarts; false: tau holds at the floor.
//   eval                evaluation model: "hard" (argmax circuit) or "soft" (softmax(theta/tau),
//                       no noise).
//   explain_max_channels  head inputs explain() may combine (2^n truth table).
//   noise_cache_mb      keep a training forward's noise factors for backward up to this size
//                       (4 bytes per theta entry per sample: 19 MB at batch 256, C = 88, D = 7);
//                       above it backward regenerates them, which is faster than streaming a
//                       cache that no longer fits in the last-level cache.
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "dlm_model.hpp"
#include "hilorl/cpp/plugin.hpp"

namespace {

using hilorl::sdk::Error;
using hilorl::sdk::require;

constexpr const char* kId = "planner.dlm";
constexpr const char* kDefaults = R"({
  "depth": 3, "width": 32, "breadth": 3, "residual": false,
  "temperature": 1.0, "noise": 0.1, "dropout": 0.001,
  "temperature_decay": 0.995, "noise_decay": 0.98, "dropout_decay": 0.98,
  "temperature_min": 0.45, "restart_at_min": true, "eval": "hard", "explain_max_channels": 12, "noise_cache_mb": 32
})";
constexpr uint32_t kMagic = 0x4D4C4448;  // "HDLM"
constexpr uint32_t kVersion = 1;

class DlmPlanner final : public hilorl::sdk::Planner {
 public:
  DlmPlanner(const hilorl::sdk::Config& cfg, hilorl::sdk::Host host) : host_(host) {
    auto key = [&](const char* k) { return std::string(kId) + "." + k; };
    shape_.depth = cfg.get<uint32_t>("depth");
    shape_.width = cfg.get<uint32_t>("width");
    shape_.residual = cfg.get<bool>("residual");
    const uint32_t breadth = cfg.get<uint32_t>("breadth");
    require(shape_.depth >= 1 && shape_.depth <= 64, HLR_ERR_INVALID_ARGUMENT, key("depth") + " must be in 1 .. 64");
    require(shape_.width >= 4 && shape_.width % 4 == 0 && shape_.width <= 4096, HLR_ERR_INVALID_ARGUMENT,
            key("width") + " must be a positive multiple of 4 (the four operator quarters), got " +
                std::to_string(shape_.width));
    require(breadth >= 1 && breadth <= 3, HLR_ERR_INVALID_ARGUMENT, key("breadth") + " must be in 1 .. 3");
    tau0_ = cfg.get<double>("temperature");
    sigma0_ = cfg.get<double>("noise");
    drop0_ = cfg.get<double>("dropout");
    tau_decay_ = cfg.get<double>("temperature_decay");
    sigma_decay_ = cfg.get<double>("noise_decay");
    drop_decay_ = cfg.get<double>("dropout_decay");
    tau_min_ = cfg.get<double>("temperature_min");
    restart_at_min_ = cfg.get<bool>("restart_at_min");
    require(tau0_ > 0 && std::isfinite(tau0_), HLR_ERR_INVALID_ARGUMENT, key("temperature") + " must be > 0");
    require(sigma0_ >= 0 && std::isfinite(sigma0_), HLR_ERR_INVALID_ARGUMENT, key("noise") + " must be >= 0");
    require(drop0_ >= 0 && drop0_ < 1, HLR_ERR_INVALID_ARGUMENT, key("dropout") + " must be in [0, 1)");
    for (auto [v, k] : {std::pair{tau_decay_, "temperature_decay"}, {sigma_decay_, "noise_decay"}, {drop_decay_, "dropout_decay"}})
      require(v > 0 && v <= 1, HLR_ERR_INVALID_ARGUMENT, key(k) + " must be in (0, 1]");
    require(tau_min_ > 0 && tau_min_ < tau0_, HLR_ERR_INVALID_ARGUMENT,
            key("temperature_min") + " must be in (0, temperature)");
    soft_eval_ = cfg.choice<bool>("eval", {{"hard", false}, {"soft", true}});
    max_channels_ = cfg.get<uint32_t>("explain_max_channels");
    require(max_channels_ >= 1 && max_channels_ <= 20, HLR_ERR_INVALID_ARGUMENT, key("explain_max_channels") + " must be in 1 .. 20");
    const double cache_mb = cfg.get<double>("noise_cache_mb");
    require(cache_mb >= 0 && std::isfinite(cache_mb), HLR_ERR_INVALID_ARGUMENT, key("noise_cache_mb") + " must be >= 0");
    cache_bytes_ = cache_mb * 1024 * 1024;
    reset_schedule();
  }

  void bind(uint32_t inputs, uint32_t options, uint64_t seed) override {
    shape_.inputs = inputs;
    shape_.options = options;
    model_.reshape(shape_);
    model_.set_noise_cache(cache_bytes_);
    model_.init(seed);
    bound_ = true;
  }

  hlr_planner_params params() override {
    bound_check("params");
    return hlr_planner_params{sizeof(hlr_planner_params), model_.param_count(), model_.params(), model_.grads()};
  }

  void forward(uint32_t batch, const double* preds, bool train, uint64_t noise_seed, double* logits) override {
    bound_check("forward");
    hilorl::sdk::check_truth_values(preds, batch, shape_.inputs);
    if (train)
      model_.forward_train(batch, preds, noise_seed, hilorl::dlm::Noise{tau_, sigma_, drop_}, logits);
    else if (soft_eval_)
      model_.forward_soft(batch, preds, tau_, logits);
    else
      model_.forward_hard(batch, preds, logits);
  }

  void backward(const double* dlogits) override {
    bound_check("backward");
    require(model_.has_train_state(), HLR_ERR_STATE, "backward needs a preceding forward with train = 1");
    model_.backward(dlogits, nullptr);
  }

  hlr_planner_schedule schedule(uint32_t event, bool succeeded) override {
    if (event == HLR_SCHEDULE_RESTART) {
      restart();
    } else if (event == HLR_SCHEDULE_EPOCH) {
      // Anneal from the first successful epoch on; a temperature at the floor means the run
      // failed to become crisp in time, so start over (DLM's restart).
      annealing_ = annealing_ || succeeded;
      if (annealing_) {
        tau_ *= tau_decay_, sigma_ *= sigma_decay_, drop_ *= drop_decay_;
        if (tau_ <= tau_min_) {
          if (restart_at_min_) {
            host_.log(HLR_LOG_INFO, kId, "temperature reached temperature_min: schedule restarts");
            restart();
          } else {
            tau_ = tau_min_;  // a fast schedule reached its floor: annealing finished, hold it
          }
        }
      }
    } else {
      throw Error(HLR_ERR_INVALID_ARGUMENT, "unknown schedule event " + std::to_string(event));
    }
    return state();
  }

  hilorl::sdk::Explanation explain(uint32_t option) const override {
    if (!bound_) throw Error(HLR_ERR_STATE, "explain called before bind");
    hilorl::sdk::check_option(option, shape_.options);
    hilorl::dlm::Explanation e = model_.explain(option, max_channels_);
    if (!e.exact)
      host_.log(HLR_LOG_WARN, kId, "explain(" + std::to_string(option) + "): the decision needs more than " +
                                       std::to_string(max_channels_) +
                                       " head inputs (explain_max_channels); the formula keeps the most relevant ones");
    return {e.indices, e.formula};
  }

  std::vector<uint8_t> save() const override {
    if (!bound_) throw Error(HLR_ERR_STATE, "save called before bind");
    hilorl::sdk::Writer w;
    w.put(kMagic);
    w.put(kVersion);
    w.put(shape_.inputs), w.put(shape_.options), w.put(shape_.depth), w.put(shape_.width);
    w.put<uint8_t>(shape_.residual ? 1 : 0);
    w.put(tau_), w.put(sigma_), w.put(drop_), w.put(restarts_);
    w.put<uint8_t>(annealing_ ? 1 : 0);
    w.put<uint64_t>(model_.param_count());
    const auto* p = reinterpret_cast<const uint8_t*>(model_.params());
    w.bytes.insert(w.bytes.end(), p, p + model_.param_count() * sizeof(double));
    w.seal();
    return w.bytes;
  }

  void load(const uint8_t* data, uint64_t size) override {
    const std::string what = std::string(kId) + " state";
    auto r = hilorl::sdk::Reader::sealed(data, size, what);
    r.expect_magic(kMagic, kVersion);
    hilorl::dlm::Shape s = shape_;
    s.inputs = r.get<uint32_t>(), s.options = r.get<uint32_t>();
    const uint32_t depth = r.get<uint32_t>(), width = r.get<uint32_t>();
    const bool residual = r.get<uint8_t>() != 0;
    if (depth != shape_.depth || width != shape_.width || residual != shape_.residual)
      throw Error(HLR_ERR_INVALID_ARGUMENT,
                  what + ": saved with depth " + std::to_string(depth) + ", width " + std::to_string(width) +
                      ", residual " + (residual ? "true" : "false") + " but this instance has depth " +
                      std::to_string(shape_.depth) + ", width " + std::to_string(shape_.width) + ", residual " +
                      (shape_.residual ? "true" : "false") + " (config keys depth / width / residual)");
    if (bound_ && (s.inputs != shape_.inputs || s.options != shape_.options))
      throw Error(HLR_ERR_INVALID_ARGUMENT, what + ": saved for " + std::to_string(s.inputs) + " inputs and " +
                                                std::to_string(s.options) + " options, bound to " +
                                                std::to_string(shape_.inputs) + " and " + std::to_string(shape_.options));
    if (s.inputs == 0 || s.options == 0) r.fail("zero inputs or options");
    const double tau = r.get<double>(), sigma = r.get<double>(), drop = r.get<double>();
    const uint32_t restarts = r.get<uint32_t>();
    const bool annealing = r.get<uint8_t>() != 0;
    if (!(tau > 0) || !(sigma >= 0) || !(drop >= 0 && drop < 1)) r.fail("schedule values out of range");
    hilorl::dlm::Model m;
    m.reshape(s);
    m.set_noise_cache(cache_bytes_);
    const uint64_t count = r.get<uint64_t>();
    if (count != m.param_count()) r.fail("parameter count " + std::to_string(count) + " does not match the shape (" + std::to_string(m.param_count()) + ")");
    for (uint64_t i = 0; i < count; ++i) {
      m.params()[i] = r.get<double>();
      if (!std::isfinite(m.params()[i])) r.fail("parameter " + std::to_string(i) + " is not finite");
    }
    r.expect_end();
    model_ = std::move(m);
    shape_ = s;
    tau_ = tau, sigma_ = sigma, drop_ = drop, restarts_ = restarts, annealing_ = annealing;
    bound_ = true;
  }

 private:
  void bound_check(const char* what) const {
    if (!bound_) throw Error(HLR_ERR_STATE, std::string(what) + " called before bind");
  }
  void reset_schedule() { tau_ = tau0_, sigma_ = sigma0_, drop_ = drop0_, annealing_ = false; }
  void restart() {
    reset_schedule();
    ++restarts_;
  }
  hlr_planner_schedule state() const {
    return hlr_planner_schedule{sizeof(hlr_planner_schedule), tau_, sigma_, drop_, restarts_};
  }

  hilorl::sdk::Host host_;
  hilorl::dlm::Shape shape_;
  hilorl::dlm::Model model_;
  bool bound_ = false, soft_eval_ = false, annealing_ = false;
  double tau0_, sigma0_, drop0_, tau_decay_, sigma_decay_, drop_decay_, tau_min_;
  double tau_ = 1, sigma_ = 0, drop_ = 0, cache_bytes_ = 0;
  uint32_t restarts_ = 0, max_channels_ = 12;
  bool restart_at_min_ = true;
};

const char* const kDocs = R"json({
    "depth": "D, the number of logic layers (the paper: 7 for highway, 3 for Fetch)",
    "width": "K, the predicates per layer, a multiple of 4",
    "breadth": "B, the units' arities 0 .. B-1 (over nullary inputs only arity 0 computes; 1..3 accepted)",
    "residual": "concatenate each layer's input to its output",
    "temperature": "tau's start value (the softmax temperature of the rule weights)",
    "noise": "sigma's start value (the scale of the Gumbel noise in training)",
    "dropout": "p's start value (the dropout on the rule weights in training)",
    "temperature_decay": "tau's factor per successful epoch",
    "noise_decay": "sigma's factor per successful epoch",
    "dropout_decay": "p's factor per successful epoch",
    "temperature_min": "tau's floor: reaching it restarts the schedule (restart_at_min) or holds there",
    "restart_at_min": "true: tau at temperature_min means the run failed and the schedule restarts; false: tau stops there",
    "eval": "\"hard\" (the argmax circuit) or \"soft\" (softmax(theta / tau), noise-free) when not training",
    "explain_max_channels": "the most head inputs explain() may combine",
    "noise_cache_mb": "keep the training noise factors for backward up to this many MiB, else regenerate them"
})json";

const hilorl::sdk::Component kComponents[] = {hilorl::sdk::planner_component<DlmPlanner>(
    kId, "Differentiable Logic Machine over nullary predicates with a linear head to one logit per option.",
    kDefaults, kDocs)};

}  // namespace

HLR_SDK_PLUGIN("hilorl-planner-dlm", "0.1.0", kComponents)
