// Estimator networks (shapes, parameter counts) and the generic trainer (resume equals an
// uninterrupted run, a non-finite loss stops training, parameter groups and loss parts).

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>

#include "core/fs.h"
#include "estimator/estimator_model.h"
#include "estimator_fixtures.h"
#include "models/cwt_cnn.h"
#include "models/seq_mlp.h"
#include "test_util.h"
#include "train/estimator_run.h"
#include "train/run_folder.h"
#include "train/trainer.h"

namespace craft {
namespace {

/// A default-sized `Net` made under seed 0, checked to have `params` parameters within 10%, in
/// eval mode.
template <typename Net>
Net default_net(double params) {
  torch::manual_seed(0);
  Net model;
  const int64_t count = models::count_parameters(*model);
  EXPECT_NEAR(static_cast<double>(count), params, 0.1 * params) << count;
  model->eval();
  return model;
}

TEST(CwtCnn, DefaultSizeAndShapes) {
  models::CwtCnn model = default_net<models::CwtCnn>(245e3);
  EXPECT_EQ(model->forward(torch::randn({2, 16, 32, 32})).sizes(), (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(model->forward(torch::randn({1, 16, 32, 64})).sizes(), (std::vector<int64_t>{1, 3}));
  EXPECT_THROW(model->forward(torch::randn({1, 8, 32, 32})), c10::Error);
}

TEST(SeqMlp, DefaultSizeAndShapes) {
  models::SeqMlp model = default_net<models::SeqMlp>(2.1e6);
  EXPECT_EQ(model->forward(torch::randn({3, 4, 1024})).sizes(), (std::vector<int64_t>{3, 3}));
  EXPECT_THROW(model->forward(torch::randn({3, 4, 512})), c10::Error);
}

TEST(EstimatorNet, NormalizationIsPerChannelAndRow) {
  estimator::EstimatorModelConfig config;
  estimator::EstimatorNet net = estimator::make_estimator_net(config, {16, 8, 4});
  const torch::Tensor x = torch::randn({10, 16, 8, 4}) * 3 + 7;
  net.fit_normalization(x);
  const auto buffers = net.module->named_buffers();
  const torch::Tensor mean = *buffers.find("input_mean");
  EXPECT_EQ(mean.sizes(), (std::vector<int64_t>{16, 8, 1}));
  EXPECT_TRUE(torch::allclose(mean, x.mean(torch::IntArrayRef{0, 3}).unsqueeze(-1)));
}

std::map<std::string, torch::Tensor> checkpoint_state(const std::string& config_json,
                                                      const std::string& path) {
  const Json config = Json::parse(config_json);
  estimator::EstimatorNet net = estimator::make_estimator_net(
      estimator::estimator_config_from_json(config).model,
      config.at("model").at("type") == "cwt_cnn" ? std::vector<int64_t>{16, 16, 16}
                                                 : std::vector<int64_t>{4, 512});
  models::load_checkpoint_weights(*net.module, path);
  std::map<std::string, torch::Tensor> state;
  for (const auto& p : net.module->named_parameters()) state[p.key()] = p.value().clone();
  for (const auto& b : net.module->named_buffers()) state[b.key()] = b.value().clone();
  return state;
}

TEST(Trainer, ResumedRunEqualsUninterruptedRun) {
  const test::TempDir root_scratch("resume");
  const std::string& root = root_scratch.path();
  test::write_synthetic_dataset(root + "/data", 3);
  // Dropout on, so the saved RNG state matters too.
  Json config = Json::parse(test::tiny_estimator_config("cwt_cnn"));
  config["model"]["dropout"] = 0.3;
  config["train"]["epochs"] = 3;
  config["train"]["log_every"] = 2;
  train::TrainRunOptions options;
  options.data_dir = root + "/data";
  options.progress = false;

  options.out_dir = root + "/full";
  const train::EstimatorRunResult full = train::train_estimator_run(config, "test", options);
  ASSERT_EQ(full.run.status, train::RunStatus::kFinished);
  EXPECT_EQ(load_json_file(options.out_dir + "/run.json"), to_json(full));
  const int64_t total = full.run.training.total_steps;
  ASSERT_GT(total, 6);

  options.out_dir = root + "/split";
  options.stop_at_step = total / 2 + 1;  // mid-epoch
  const train::EstimatorRunResult first = train::train_estimator_run(config, "test", options);
  EXPECT_EQ(first.run.status, train::RunStatus::kStopped);
  EXPECT_EQ(to_json(first).at("status"), "stopped");
  EXPECT_EQ(first.run.training.steps, total / 2 + 1);
  options.stop_at_step = 0;
  options.resume = true;
  const train::EstimatorRunResult second = train::train_estimator_run(Json(), "test", options);
  EXPECT_EQ(second.run.status, train::RunStatus::kFinished);
  EXPECT_EQ(second.run.training.steps, total);

  const auto a = checkpoint_state(config.dump(), root + "/full/last.pt");
  const auto b = checkpoint_state(config.dump(), root + "/split/last.pt");
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, tensor] : a) {
    EXPECT_TRUE(torch::equal(tensor, b.at(name))) << name << " differs after resume";
  }
  EXPECT_EQ(full.run.training.best_step, second.run.training.best_step);
  const auto ma = train::read_metrics(root + "/full/metrics.jsonl");
  const auto mb = train::read_metrics(root + "/split/metrics.jsonl");
  ASSERT_EQ(ma.size(), mb.size());
  for (size_t i = 0; i < ma.size(); ++i) {
    EXPECT_EQ(ma[i].at("step"), mb[i].at("step"));
    EXPECT_DOUBLE_EQ(ma[i].at("loss").get<double>(), mb[i].at("loss").get<double>()) << i;
  }

  // A resume may extend the run but not change what it trains.
  Json changed = config;
  changed["model"]["channels"] = {8, 32};
  EXPECT_THROW(train::train_estimator_run(changed, "test", options), Error);
}

train::TrainerConfig tiny_trainer_config(int64_t steps) {
  train::TrainerConfig config;
  config.base.steps = steps;
  config.base.batch_size = 4;
  return config;
}

train::TrainerOptions quiet_options(const std::string& run_dir) {
  train::TrainerOptions options;
  options.run_dir = run_dir;
  options.progress = false;
  return options;
}

class NanTask : public train::TrainTask {
 public:
  NanTask() : linear_(torch::nn::Linear(2, 1)) {}
  torch::nn::Module& module() override { return *linear_; }
  int64_t num_train_samples() const override { return 8; }
  torch::Tensor train_loss(const torch::Tensor& indices, const torch::Device&) override {
    const torch::Tensor loss = linear_->forward(torch::ones({indices.size(0), 2})).mean();
    return ++calls_ >= 3 ? loss * std::numeric_limits<float>::quiet_NaN() : loss;
  }
  train::Validation validate(const torch::Device&) override { return {}; }

 private:
  torch::nn::Linear linear_;
  int calls_ = 0;
};

TEST(Trainer, NonFiniteLossStopsWithAClearError) {
  const test::TempDir scratch("nan");
  const std::string& dir = scratch.path();
  NanTask task;
  train::TrainerConfig config = tiny_trainer_config(10);
  const train::TrainerOptions options = quiet_options(dir);
  try {
    train::run_training(task, config, options);
    FAIL() << "a NaN loss did not stop training";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("non-finite"), std::string::npos) << message;
    EXPECT_NE(message.find("step 3"), std::string::npos) << message;
  }
}

TEST(Trainer, CheckpointOfAnotherShapeIsRefused) {
  const test::TempDir scratch("shape");
  const std::string& dir = scratch.path();
  NanTask task;  // only to write a checkpoint through the trainer
  train::TrainerConfig config = tiny_trainer_config(2);
  const train::TrainerOptions options = quiet_options(dir);
  train::run_training(task, config, options);
  torch::nn::Linear other(3, 1);
  EXPECT_THROW(models::load_checkpoint_weights(*other, dir + "/last.pt"), Error);
}

// Weight and bias in their own groups; the weight's lr is 0, so only the bias may move.
class GroupTask : public train::TrainTask {
 public:
  explicit GroupTask(bool cover_bias = true)
      : linear_(torch::nn::Linear(2, 1)), cover_bias_(cover_bias) {}
  torch::nn::Module& module() override { return *linear_; }
  std::vector<train::ParameterGroup> parameter_groups() override {
    std::vector<train::ParameterGroup> groups = {{{linear_->weight}, 0.0}};
    if (cover_bias_) groups.push_back({{linear_->bias}, -1.0});
    return groups;
  }
  int64_t num_train_samples() const override { return 8; }
  torch::Tensor train_loss(const torch::Tensor& indices, const torch::Device&) override {
    const torch::Tensor loss = linear_->forward(torch::ones({indices.size(0), 2})).pow(2).mean();
    parts_ = {{"half", 0.5 * loss.item<double>()}};
    return loss;
  }
  std::map<std::string, double> last_loss_parts() const override { return parts_; }
  train::Validation validate(const torch::Device&) override { return {}; }

  torch::nn::Linear linear_;

 private:
  bool cover_bias_;
  std::map<std::string, double> parts_;
};

TEST(Trainer, GroupsKeepTheirLearningRatesAndLossPartsAreLogged) {
  const test::TempDir scratch("groups");
  const std::string& dir = scratch.path();
  torch::manual_seed(0);
  GroupTask task;
  const torch::Tensor weight = task.linear_->weight.detach().clone();
  const torch::Tensor bias = task.linear_->bias.detach().clone();
  train::TrainerConfig config = tiny_trainer_config(6);
  config.base.lr = 0.05;
  config.base.log_every = 3;
  const train::TrainerOptions options = quiet_options(dir);
  train::run_training(task, config, options);
  EXPECT_TRUE(torch::equal(task.linear_->weight.detach(), weight));
  EXPECT_FALSE(torch::allclose(task.linear_->bias.detach(), bias));
  int lines = 0;
  for (const auto& m : train::read_metrics(dir + "/metrics.jsonl")) {
    if (m.contains("val_loss")) continue;
    ASSERT_TRUE(m.contains("half")) << m.dump();
    EXPECT_NEAR(m.at("half").get<double>(), 0.5 * m.at("loss").get<double>(), 1e-9);
    ++lines;
  }
  EXPECT_EQ(lines, 2);
}

// A task that leaves a parameter out is a programming error: an invariant failure.
TEST(TrainerDeathTest, ParameterOutsideEveryGroupIsRefused) {
  ::testing::FLAGS_gtest_death_test_style = "threadsafe";
  GroupTask task(/*cover_bias=*/false);
  train::TrainerConfig config = tiny_trainer_config(2);
  // No scratch folder: the check fires before the run folder is touched, and the death test's
  // child, which re-runs this body and then aborts, would leave one of its own behind.
  const train::TrainerOptions options = quiet_options("/nonexistent/craft-ungrouped-run");
  EXPECT_DEATH(train::run_training(task, config, options), "'bias' is in 0 optimizer groups");
}

// The z a policy trains on (data.affordance_from "estimator") is what the online evaluation
// confirms, step for step; a filter override only changes the filter.
TEST(EstimatedAffordance, MatchesTheOnlineEvaluationAndTakesTheFilterOverride) {
  const test::TempDir root_scratch("estimated-z");
  const std::string& root = root_scratch.path();
  test::write_synthetic_dataset(root + "/data", 3);
  train::TrainRunOptions options;
  options.data_dir = root + "/data";
  options.out_dir = root + "/run";
  options.progress = false;
  train::train_estimator_run(Json::parse(test::tiny_estimator_config("cwt_cnn")), "test", options);
  train::EstimatorEvalOptions eval;
  eval.run_dir = options.out_dir;
  eval.progress = false;
  train::evaluate_estimator_run(eval);
  const auto online = train::read_metrics(options.out_dir + "/online_steps.jsonl");
  ASSERT_FALSE(online.empty());
  std::vector<std::string> paths;
  for (const Json& episode : online) {
    paths.push_back(root + "/data/" + episode.at("name").get<std::string>());
  }

  const train::EstimatedAffordance same =
      train::estimate_affordance_states(options.out_dir, paths, Json::object(), false);
  ASSERT_EQ(same.states.size(), online.size());
  int64_t agree = 0, total = 0;
  for (size_t e = 0; e < online.size(); ++e) {
    const auto states = online[e].at("states").get<std::vector<int>>();
    const auto truth = online[e].at("truth").get<std::vector<int>>();
    ASSERT_EQ(same.states[e].size(), states.size());
    for (size_t t = 0; t < states.size(); ++t) {
      EXPECT_EQ(same.states[e][t], states[t]) << paths[e] << " step " << t;
      agree += same.states[e][t] == truth[t];
      ++total;
    }
  }
  EXPECT_NEAR(same.label_agreement, static_cast<double>(agree) / static_cast<double>(total), 1e-12);
  EXPECT_GT(same.label_agreement, 0.5);  // a trained estimator, not a constant
  EXPECT_EQ(same.filter.at("duration_ms"), 40.0);

  // The duration filter confirms the first contact only after the class has led for
  // duration_ms: 400 ms holds it back at least (400 - 40) ms = 18 steps longer than 40 ms.
  const train::EstimatedAffordance slow =
      train::estimate_affordance_states(options.out_dir, paths, {{"duration_ms", 400.0}}, false);
  EXPECT_EQ(slow.filter.at("duration_ms"), 400.0);
  EXPECT_EQ(slow.filter.at("ema_alpha"), 0.5);
  auto first_contact = [](const std::vector<uint8_t>& states) {
    return static_cast<int64_t>(
        std::find_if(states.begin(), states.end(), [](uint8_t z) { return z != 0; }) -
        states.begin());
  };
  for (size_t e = 0; e < paths.size(); ++e) {
    const int64_t fast_step = first_contact(same.states[e]);
    ASSERT_LT(fast_step, static_cast<int64_t>(same.states[e].size())) << paths[e];
    EXPECT_GE(first_contact(slow.states[e]), fast_step + 18) << paths[e];
  }

  try {
    train::estimate_affordance_states(options.out_dir, paths, {{"duration", 400.0}}, false);
    FAIL() << "an unknown filter key was accepted";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("config.json with the filter {\"duration\":400.0}: unknown key "
                           "'online.duration'"),
              std::string::npos)
        << message;
  }
  try {
    train::estimate_affordance_states(root + "/data", paths, Json::object(), false);
    FAIL() << "a data folder was taken for an estimator run";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected a trained run folder"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace craft
