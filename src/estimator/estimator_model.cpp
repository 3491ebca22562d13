#include "estimator/estimator_model.h"

#include <torch/torch.h>

#include "models/cwt_cnn.h"
#include "models/seq_mlp.h"

namespace craft::estimator {

namespace {

// Standard deviation floor: a channel that never varies (a dead magnetometer, a band above
// the sensor's content) must not blow up the standardised input.
constexpr double kStdFloor = 1e-4;

/// Points `net` at `model`, whose inputs are standardised with statistics over `stat_dims` of
/// the training samples (the sample dim and the time dim), one per remaining index.
template <typename Model>
void bind_model(EstimatorNet& net, Model model, std::vector<int64_t> stat_dims) {
  net.module = model.ptr();
  net.forward = [model](const torch::Tensor& x) mutable { return model->forward(x); };
  net.fit_normalization = [model, stat_dims](const torch::Tensor& x) mutable {
    const torch::IntArrayRef dims(stat_dims);
    const auto mean = x.mean(dims).unsqueeze(-1);
    const auto std = x.std(dims, /*unbiased=*/false).clamp_min(kStdFloor).unsqueeze(-1);
    model->set_input_normalization(mean, std);
  };
}

}  // namespace

EstimatorInput estimator_input_for(const EstimatorModelConfig& config) {
  return config.uses_scalograms() ? EstimatorInput::kScalograms : EstimatorInput::kBandpassed;
}

EstimatorNet make_estimator_net(const EstimatorModelConfig& config,
                                const std::vector<int64_t>& sample_shape) {
  EstimatorNet net;
  net.sample_shape = sample_shape;
  net.input = estimator_input_for(config);
  if (config.uses_scalograms()) {
    CRAFT_DEMAND(sample_shape.size() == 3, "scalogram samples are [C, F, W]");
    models::CwtCnnOptions o;
    o.in_channels = sample_shape[0];
    o.in_height = sample_shape[1];
    o.channels = config.channels;
    o.stem_stride = config.stem_stride;
    o.dropout = config.dropout;
    // Per (channel, frequency row) over samples and time columns: spectra fall with
    // frequency, so a single per-channel scale would drown the high rows.
    bind_model(net, models::CwtCnn(o), {0, 3});
  } else {
    CRAFT_DEMAND(sample_shape.size() == 2, "band-passed samples are [C, L]");
    models::SeqMlpOptions o;
    o.in_channels = sample_shape[0];
    o.in_samples = sample_shape[1];
    o.hidden = config.hidden;
    o.dropout = config.dropout;
    bind_model(net, models::SeqMlp(o), {0, 2});
  }
  return net;
}

std::vector<std::array<float, kNumAffordances>> estimator_probabilities(
    EstimatorNet& net, const EstimatorSamples& samples, int64_t batch_size) {
  torch::NoGradGuard no_grad;
  net.module->eval();
  const auto parameters = net.module->parameters();
  const torch::Device device =
      parameters.empty() ? torch::Device(torch::kCPU) : parameters.front().device();
  std::vector<int64_t> shape = {samples.size()};
  shape.insert(shape.end(), samples.sample_shape.begin(), samples.sample_shape.end());
  const torch::Tensor all =
      torch::from_blob(const_cast<float*>(samples.data.data()), shape, torch::kFloat);
  std::vector<std::array<float, kNumAffordances>> out(static_cast<size_t>(samples.size()));
  for (int64_t begin = 0; begin < samples.size(); begin += batch_size) {
    const int64_t end = std::min(samples.size(), begin + batch_size);
    const torch::Tensor probs = torch::softmax(net.forward(all.slice(0, begin, end).to(device)), 1)
                                    .to(torch::kCPU)
                                    .contiguous();
    const float* p = probs.data_ptr<float>();
    for (int64_t i = begin; i < end; ++i) {
      for (int k = 0; k < kNumAffordances; ++k) {
        out[static_cast<size_t>(i)][static_cast<size_t>(k)] = p[(i - begin) * kNumAffordances + k];
      }
    }
  }
  return out;
}

}  // namespace craft::estimator
