// planner.mlp: the non-logical comparison point for planner.dlm: an MLP from the input
// predicates to one logit per option (hilorl::nn, double precision for the ABI's buffers).
//
// Config (every key with its default):
//   hidden [64, 64]       hidden layer sizes (may be empty: a linear planner).
//   activation "relu"     hidden activation: "relu", "tanh" or "identity".
//   output_scale 0.01     the output layer's init range is scaled by this (logits start near 0,
//                         PPO's usual choice).
//   explain_top 8         how many inputs explain() returns.
// There is no noise: train and evaluation forwards are the same function, noise_seed is unused
// and the schedule only counts restarts. explain(option) returns no formula ("") and, as the
// focused predicates, the explain_top inputs with the largest L2 norm of their first-layer
// weight column (the option does not change it: the first layer is shared), most important
// first.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include "hilorl/cpp/plugin.hpp"
#include "hilorl/nn/nn.hpp"

namespace {

using hilorl::sdk::Error;
using hilorl::sdk::require;
namespace nn = hilorl::nn;

constexpr const char* kId = "planner.mlp";
constexpr const char* kDefaults =
    R"({"hidden": [64, 64], "activation": "relu", "output_scale": 0.01, "explain_top": 8})";
constexpr uint32_t kMagic = 0x504C4D48;  // "HMLP"
constexpr uint32_t kVersion = 1;

class MlpPlanner final : public hilorl::sdk::Planner {
 public:
  MlpPlanner(const hilorl::sdk::Config& cfg, hilorl::sdk::Host) {
    const auto& h = cfg.at("hidden");
    require(h.is_array(), HLR_ERR_INVALID_ARGUMENT, std::string(kId) + ".hidden must be an array of layer sizes");
    for (size_t i = 0; i < h.size(); ++i) {
      require(h[i].is_number_unsigned() && h[i].get<uint64_t>() >= 1 && h[i].get<uint64_t>() <= 65536,
              HLR_ERR_INVALID_ARGUMENT,
              std::string(kId) + ".hidden[" + std::to_string(i) + "] must be a layer size in 1 .. 65536, got " + h[i].dump());
      hidden_.push_back(h[i].get<int>());
    }
    const std::string act = cfg.get<std::string>("activation");
    try {
      act_ = nn::activation_from_string(act);
    } catch (const std::exception&) {
      throw Error(HLR_ERR_INVALID_ARGUMENT,
                  std::string(kId) + ".activation must be \"relu\", \"tanh\" or \"identity\", got \"" + act + "\"");
    }
    scale_ = cfg.get<double>("output_scale");
    require(scale_ > 0 && std::isfinite(scale_), HLR_ERR_INVALID_ARGUMENT, std::string(kId) + ".output_scale must be > 0");
    top_ = cfg.get<uint32_t>("explain_top");
    require(top_ >= 1, HLR_ERR_INVALID_ARGUMENT, std::string(kId) + ".explain_top must be >= 1");
  }

  void bind(uint32_t inputs, uint32_t options, uint64_t seed) override {
    shape(inputs, options);
    nn::Rng rng(seed);
    net_.init(rng, scale_);
    net_.zero_grad();
  }

  hlr_planner_params params() override {
    bound_check("params");
    return hlr_planner_params{sizeof(hlr_planner_params), net_.size(), net_.params(), net_.grads()};
  }

  void forward(uint32_t batch, const double* preds, bool train, uint64_t, double* logits) override {
    bound_check("forward");
    hilorl::sdk::check_truth_values(preds, batch, inputs_);
    // The sample layout (sample j at j * inputs) is nn's column-major inputs x batch.
    const double* y = net_.forward(preds, static_cast<int>(batch));
    std::copy(y, y + static_cast<size_t>(batch) * options_, logits);
    if (train) {
      // Keep the training batch: an evaluation forward in between must not change what
      // backward differentiates.
      train_x_.assign(preds, preds + static_cast<size_t>(batch) * inputs_);  // grows only: no allocation once the batch size is seen
      train_batch_ = batch;
      stale_ = false;
    } else if (train_batch_) {
      stale_ = true;
    }
  }

  void backward(const double* dlogits) override {
    bound_check("backward");
    require(train_batch_ > 0, HLR_ERR_STATE, "backward needs a preceding forward with train = 1");
    if (stale_) net_.forward(train_x_.data(), static_cast<int>(train_batch_)), stale_ = false;
    net_.backward(dlogits, nullptr, true);
  }

  hlr_planner_schedule schedule(uint32_t event, bool) override { return hilorl::sdk::count_restarts(event, restarts_); }

  hilorl::sdk::Explanation explain(uint32_t option) const override {
    bound_check("explain");
    hilorl::sdk::check_option(option, options_);
    // First-layer weights: out x in, column-major, so column i (input i) is contiguous.
    const int out = net_.sizes()[1];
    std::vector<double> norm(inputs_, 0.0);
    for (uint32_t i = 0; i < inputs_; ++i)
      for (int r = 0; r < out; ++r) {
        const double w = net_.params()[static_cast<size_t>(i) * out + r];
        norm[i] += w * w;
      }
    std::vector<uint32_t> idx(inputs_);
    std::iota(idx.begin(), idx.end(), 0u);
    std::stable_sort(idx.begin(), idx.end(), [&](uint32_t a, uint32_t b) { return norm[a] > norm[b]; });
    idx.resize(std::min<size_t>(top_, idx.size()));
    return {idx, ""};
  }

  std::vector<uint8_t> save() const override {
    bound_check("save");
    hilorl::sdk::Writer w;
    w.bytes.reserve(64 + net_.size() * sizeof(double));  // one allocation
    w.put(kMagic), w.put(kVersion), w.put(inputs_), w.put(options_), w.put(restarts_);
    net_.save(w);
    w.seal();
    return w.bytes;
  }

  void load(const uint8_t* data, uint64_t size) override {
    const std::string what = std::string(kId) + " state";
    auto r = hilorl::sdk::Reader::sealed(data, size, what);
    r.expect_magic(kMagic, kVersion);
    const uint32_t inputs = r.get<uint32_t>(), options = r.get<uint32_t>(), restarts = r.get<uint32_t>();
    if (inputs == 0 || options == 0) r.fail("zero inputs or options");
    if (inputs_ && (inputs != inputs_ || options != options_))
      throw Error(HLR_ERR_INVALID_ARGUMENT, what + ": saved for " + std::to_string(inputs) + " inputs and " +
                                                std::to_string(options) + " options, bound to " +
                                                std::to_string(inputs_) + " and " + std::to_string(options_));
    nn::Mlp<double> net(layer_sizes(inputs, options), act_, nn::Activation::identity);
    try {
      net.load(r, what);
    } catch (const Error& e) {
      // A well-formed blob of another architecture names the config keys.
      throw Error(e.status, std::string(e.what()) + " (config keys hidden / activation)");
    }
    r.expect_end();
    for (size_t i = 0; i < net.size(); ++i)
      if (!std::isfinite(net.params()[i])) r.fail("parameter " + std::to_string(i) + " is not finite");
    net_ = net;
    net_.zero_grad();
    inputs_ = inputs, options_ = options, restarts_ = restarts;
    train_batch_ = 0;
  }

 private:
  void shape(uint32_t inputs, uint32_t options) {
    net_ = nn::Mlp<double>(layer_sizes(inputs, options), act_, nn::Activation::identity);
    inputs_ = inputs, options_ = options;
    train_batch_ = 0;
  }
  std::vector<int> layer_sizes(uint32_t inputs, uint32_t options) const {
    std::vector<int> sizes;
    sizes.reserve(hidden_.size() + 2);
    sizes.push_back(static_cast<int>(inputs));
    for (int h : hidden_) sizes.push_back(h);
    sizes.push_back(static_cast<int>(options));
    return sizes;
  }
  void bound_check(const char* what) const {
    if (!inputs_) throw Error(HLR_ERR_STATE, std::string(what) + " called before bind");
  }

  std::vector<int> hidden_;
  nn::Activation act_ = nn::Activation::relu;
  double scale_ = 0.01;
  uint32_t top_ = 8, inputs_ = 0, options_ = 0, restarts_ = 0, train_batch_ = 0;
  bool stale_ = false;
  nn::Mlp<double> net_;
  std::vector<double> train_x_;
};

const char* const kDocs = R"json({
    "hidden": "hidden layer sizes ([] = linear)",
    "activation": "\"relu\", \"tanh\" or \"identity\"",
    "output_scale": "scale of the output layer's initial weights (logits start near 0)",
    "explain_top": "how many inputs explain() returns (those with the largest first-layer weights)"
})json";

const hilorl::sdk::Component kComponents[] = {hilorl::sdk::planner_component<MlpPlanner>(
    kId, "MLP planner over the input predicates: the neural baseline (no formula in explain).", kDefaults, kDocs)};

}  // namespace

HLR_SDK_PLUGIN("hilorl-planner-mlp", "0.1.0", kComponents)
