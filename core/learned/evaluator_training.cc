#include "core/learned/evaluator_training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "core/grasp_crop.h"
#include "core/learned/pointnet_model.h"

namespace vfas::core::learned {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << "EvaluatorTrainingConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

/// Fisher–Yates with draws taken straight from the generator (std::shuffle's use of it is
/// implementation-defined; this keeps a split the same across standard libraries).
template <typename T>
void Shuffle(std::vector<T>* v, std::mt19937_64* rng) {
  for (std::size_t i = v->size(); i > 1; --i) {
    const std::size_t j = (*rng)() % i;
    std::swap((*v)[i - 1], (*v)[j]);
  }
}

nlohmann::json MetricsJson(const BinaryMetrics& m) {
  const auto finite_or_null = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  return {{"count", m.count},         {"positives", m.positives},       {"accuracy", m.accuracy},
          {"precision", m.precision}, {"recall", m.recall},             {"auc", finite_or_null(m.auc)}};
}

/// (sample) -> augmented copy: a random share of the points dropped (order kept), Gaussian noise
/// on every coordinate. Writes the kept points to `out` and returns their count.
int Augment(std::span<const float> points, int num_points, double max_dropout, double noise_m,
            std::mt19937_64* rng, float* out) {
  std::uniform_real_distribution<double> share(0.0, max_dropout);
  std::normal_distribution<float> noise(0.0f, static_cast<float>(noise_m));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int keep = num_points - static_cast<int>(std::floor(share(*rng) * num_points));
  // selection sampling: exactly `keep` of the points, in order
  int kept = 0;
  for (int i = 0; i < num_points && kept < keep; ++i) {
    if (unit(*rng) * (num_points - i) >= keep - kept) continue;
    for (int a = 0; a < 3; ++a) out[3 * kept + a] = points[3 * i + a] + (noise_m > 0.0 ? noise(*rng) : 0.0f);
    ++kept;
  }
  return kept;
}

std::string FormatMetrics(const BinaryMetrics& m) {
  char line[160];
  std::snprintf(line, sizeof(line), "acc %.3f prec %.3f rec %.3f auc %.4f (n %d)", m.accuracy, m.precision,
                m.recall, m.auc, m.count);
  return line;
}

}  // namespace

ObjectSplit SplitByObject(const GraspDataset& data, int num_held_out_objects, double val_grasp_fraction,
                          std::uint64_t seed) {
  std::map<std::string, int> samples_per_object;  // sorted by name
  for (int i = 0; i < data.size(); ++i) ++samples_per_object[data.object_names.at(data.object_index[i])];
  const int objects = static_cast<int>(samples_per_object.size());
  if (num_held_out_objects < 0 || (num_held_out_objects > 0 && num_held_out_objects >= objects)) {
    throw std::invalid_argument("SplitByObject: held-out objects must be in [0, " + std::to_string(objects) +
                                ") for a dataset with samples of " + std::to_string(objects) +
                                " objects, got " + std::to_string(num_held_out_objects));
  }
  if (!(val_grasp_fraction >= 0.0 && val_grasp_fraction < 1.0)) {
    throw std::invalid_argument("SplitByObject: val_grasp_fraction must be in [0, 1), got " +
                                std::to_string(val_grasp_fraction));
  }
  std::vector<std::string> names;
  for (const auto& [name, count] : samples_per_object) names.push_back(name);
  std::mt19937_64 rng(seed);
  Shuffle(&names, &rng);
  ObjectSplit split;
  split.held_out_objects.assign(names.begin(), names.begin() + num_held_out_objects);
  std::vector<char> held(data.object_names.size(), 0);
  for (std::size_t o = 0; o < data.object_names.size(); ++o) {
    held[o] = std::find(split.held_out_objects.begin(), split.held_out_objects.end(), data.object_names[o]) !=
              split.held_out_objects.end();
  }
  std::mt19937_64 grasp_rng(seed ^ 0x5bd1e995ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < data.size(); ++i) {
    if (held[data.object_index[i]]) {
      split.held_out.push_back(i);
    } else if (unit(grasp_rng) < val_grasp_fraction) {
      split.val_grasps.push_back(i);
    } else {
      split.train.push_back(i);
    }
  }
  return split;
}

std::vector<int> SamplesOfObjects(const GraspDataset& data, std::span<const std::string> names) {
  std::vector<char> wanted(data.object_names.size(), 0);
  for (std::size_t o = 0; o < data.object_names.size(); ++o) {
    wanted[o] = std::find(names.begin(), names.end(), data.object_names[o]) != names.end();
  }
  std::vector<int> indices;
  for (int i = 0; i < data.size(); ++i) {
    if (wanted[data.object_index[i]]) indices.push_back(i);
  }
  return indices;
}

void EvaluatorTrainingConfig::Validate() const {
  arch.Validate();
  Require(epochs >= 1, "epochs", epochs, ">= 1");
  Require(batch_size >= 2, "batch_size", batch_size, ">= 2 (BatchNorm needs two samples)");
  Require(learning_rate > 0.0, "learning_rate", learning_rate, "> 0");
  Require(final_learning_rate > 0.0 && final_learning_rate <= learning_rate, "final_learning_rate",
          final_learning_rate, "in (0, learning_rate]");
  Require(weight_decay >= 0.0, "weight_decay", weight_decay, ">= 0");
  Require(held_out_objects >= 0, "held_out_objects", held_out_objects, ">= 0");
  Require(val_grasp_fraction >= 0.0 && val_grasp_fraction < 1.0, "val_grasp_fraction", val_grasp_fraction,
          "in [0, 1)");
  Require(point_noise_m >= 0.0 && point_noise_m <= 0.05, "point_noise_m", point_noise_m, "in [0, 0.05]");
  Require(max_point_dropout >= 0.0 && max_point_dropout < 1.0, "max_point_dropout", max_point_dropout,
          "in [0, 1)");
  Require(log_every_batches >= 0, "log_every_batches", log_every_batches, ">= 0");
  Require(num_threads >= 0, "num_threads", num_threads, ">= 0");
}

TrainingResult TrainEvaluator(const GraspDataset& data, const EvaluatorTrainingConfig& config,
                              std::ostream* log) {
  using Clock = std::chrono::steady_clock;
  config.Validate();
  if (config.num_threads > 0) torch::set_num_threads(config.num_threads);
  torch::manual_seed(config.seed);
  TrainingResult result;
  result.split = SplitByObject(data, config.held_out_objects, config.val_grasp_fraction, config.seed);
  const std::vector<int>& train = result.split.train;
  const int positives = static_cast<int>(
      std::count_if(train.begin(), train.end(), [&](int i) { return data.label[i] != 0; }));
  const int negatives = static_cast<int>(train.size()) - positives;
  if (positives == 0 || negatives == 0 || train.size() < 2) {
    throw std::invalid_argument("TrainEvaluator: the training split has " + std::to_string(positives) +
                                " successes and " + std::to_string(negatives) + " failures; both are needed");
  }
  // class balancing: each class carries half the loss
  const float weight_pos = static_cast<float>(train.size()) / (2.0f * positives);
  const float weight_neg = static_cast<float>(train.size()) / (2.0f * negatives);

  PointNetEvaluatorNet net = nullptr;
  if (config.init_path.empty()) {
    net = PointNetEvaluatorNet(config.arch);
  } else {
    EvaluatorModelInfo init_info;
    net = LoadEvaluatorModel(config.init_path, &init_info);
    if (!(init_info.config == config.arch)) {
      throw std::invalid_argument("TrainEvaluator: init weights " + config.init_path.string() +
                                  " are of architecture '" + init_info.config.name + "', not '" +
                                  config.arch.name + "'");
    }
    // the held-out figures mean something only if the start never trained on those objects
    if (log && init_info.held_out_objects != result.split.held_out_objects) {
      *log << "warning: " << config.init_path.string()
           << " held out other objects than this split: its held-out figures include trained-on objects\n";
    }
  }
  torch::optim::Adam optimizer(
      net->parameters(), torch::optim::AdamOptions(config.learning_rate).weight_decay(config.weight_decay));
  const std::vector<float> gripper = PandaGripperSurfacePoints(config.arch.gripper_points);
  const int p = data.points_per_crop;
  const int b_max = config.batch_size;
  std::vector<float> points(static_cast<std::size_t>(b_max) * p * 3, 0.0f);
  std::vector<int> counts(b_max);
  torch::Tensor targets = torch::empty({b_max});
  torch::Tensor weights = torch::empty({b_max});
  GroupedBatch grouped;
  std::mt19937_64 rng(config.seed * 0x9e3779b97f4a7c15ULL + 1);

  const int batches_per_epoch = static_cast<int>((train.size() + b_max - 1) / b_max);
  const double total_steps = static_cast<double>(config.epochs) * batches_per_epoch;
  long step = 0;
  if (log) {
    *log << "training " << config.arch.name << " (" << config.arch.NumParameters() << " parameters, "
         << config.arch.FlopsPerCrop() / 1e6 << " MFLOP/crop) on " << train.size() << " samples ("
         << positives << " successes), " << result.split.val_grasps.size() << " validation grasps, "
         << result.split.held_out.size() << " samples of held-out objects:";
    for (const std::string& name : result.split.held_out_objects) *log << " " << name;
    *log << "\n" << std::flush;
  }
  nlohmann::json history = nlohmann::json::array();
  std::vector<int> order = train;
  for (int epoch = 1; epoch <= config.epochs; ++epoch) {
    const Clock::time_point epoch_start = Clock::now();
    Shuffle(&order, &rng);
    net->train();
    double loss_sum = 0.0, window_loss = 0.0;
    long correct = 0, seen = 0, window_correct = 0, window_seen = 0;
    Clock::time_point window_start = Clock::now();
    for (int batch = 0; batch < batches_per_epoch; ++batch) {
      const int begin = batch * b_max;
      const int nb = std::min<int>(b_max, static_cast<int>(order.size()) - begin);
      if (nb < 2) break;  // BatchNorm needs two samples
      // (samples) -> augmented batch
      float* target = targets.data_ptr<float>();
      float* weight = weights.data_ptr<float>();
      for (int i = 0; i < nb; ++i) {
        const int s = order[begin + i];
        counts[i] = Augment(data.crop(s), data.num_points[s], config.max_point_dropout, config.point_noise_m, &rng,
                            points.data() + static_cast<std::size_t>(i) * p * 3);
        target[i] = data.label[s] ? 1.0f : 0.0f;
        weight[i] = data.label[s] ? weight_pos : weight_neg;
      }
      grouped.Group(config.arch, std::span<const float>(points.data(), static_cast<std::size_t>(nb) * p * 3), p,
                    std::span<const int>(counts.data(), nb), gripper);
      // cosine decay of the learning rate over all batches
      const double lr = config.final_learning_rate + 0.5 * (config.learning_rate - config.final_learning_rate) *
                                                         (1.0 + std::cos(std::numbers::pi * step / total_steps));
      for (auto& group : optimizer.param_groups()) {
        static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
      }
      const torch::Tensor logits = net->forward(grouped);
      const torch::Tensor loss = torch::binary_cross_entropy_with_logits(
          logits, targets.narrow(0, 0, nb), weights.narrow(0, 0, nb), {}, at::Reduction::Mean);
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
      ++step;
      const double batch_loss = loss.item<double>();
      const long batch_correct =
          (logits.detach().gt(0.0) == targets.narrow(0, 0, nb).gt(0.5)).sum().item<long>();
      loss_sum += batch_loss * nb;
      correct += batch_correct;
      seen += nb;
      window_loss += batch_loss * nb;
      window_correct += batch_correct;
      window_seen += nb;
      if (log && config.log_every_batches > 0 &&
          ((batch + 1) % config.log_every_batches == 0 || batch + 1 == batches_per_epoch)) {
        const double s = std::chrono::duration<double>(Clock::now() - window_start).count();
        char line[200];
        std::snprintf(line, sizeof(line), "epoch %d/%d batch %d/%d loss %.4f acc %.3f lr %.2e %.0f samples/s\n",
                      epoch, config.epochs, batch + 1, batches_per_epoch, window_loss / window_seen,
                      static_cast<double>(window_correct) / window_seen, lr, window_seen / std::max(s, 1e-9));
        *log << line << std::flush;
        window_loss = 0.0;
        window_correct = window_seen = 0;
        window_start = Clock::now();
      }
    }
    const double train_s = std::chrono::duration<double>(Clock::now() - epoch_start).count();

    // validation: held-out grasps of the training objects, and the held-out objects
    net->eval();
    EpochStats stats;
    stats.epoch = epoch;
    stats.train_loss = loss_sum / std::max<long>(seen, 1);
    stats.train_accuracy = static_cast<double>(correct) / std::max<long>(seen, 1);
    stats.samples_per_s = seen / std::max(train_s, 1e-9);
    {
      PointNetGraspEvaluator evaluator(*net);
      const std::vector<int>& val = result.split.val_grasps;
      const std::vector<int>& held = result.split.held_out;
      stats.val_grasps = CalcBinaryMetrics(EvaluateSamples(evaluator, data, val, gripper), LabelsOf(data, val));
      stats.held_out = CalcBinaryMetrics(EvaluateSamples(evaluator, data, held, gripper), LabelsOf(data, held));
    }
    stats.seconds = std::chrono::duration<double>(Clock::now() - epoch_start).count();
    result.epochs.push_back(stats);
    history.push_back({{"epoch", epoch},
                       {"train_loss", stats.train_loss},
                       {"train_accuracy", stats.train_accuracy},
                       {"val_grasps", MetricsJson(stats.val_grasps)},
                       {"held_out_objects", MetricsJson(stats.held_out)},
                       {"seconds", stats.seconds}});
    if (log) {
      char line[120];
      std::snprintf(line, sizeof(line), "epoch %d/%d done in %.0f s: train loss %.4f acc %.3f (%.0f samples/s)\n",
                    epoch, config.epochs, stats.seconds, stats.train_loss, stats.train_accuracy,
                    stats.samples_per_s);
      *log << line << "  validation grasps: " << FormatMetrics(stats.val_grasps)
           << "\n  held-out objects:  " << FormatMetrics(stats.held_out) << "\n"
           << std::flush;
    }
    if (!config.out_path.empty()) {
      EvaluatorModelInfo info;
      info.config = config.arch;
      info.held_out_objects = result.split.held_out_objects;
      info.training_json = nlohmann::json{{"command", config.command},
                                          {"init", config.init_path.string()},
                                          {"seed", config.seed},
                                          {"epochs", config.epochs},
                                          {"epochs_done", epoch},
                                          {"batch_size", config.batch_size},
                                          {"learning_rate", config.learning_rate},
                                          {"final_learning_rate", config.final_learning_rate},
                                          {"weight_decay", config.weight_decay},
                                          {"point_noise_m", config.point_noise_m},
                                          {"max_point_dropout", config.max_point_dropout},
                                          {"val_grasp_fraction", config.val_grasp_fraction},
                                          {"train_samples", train.size()},
                                          {"train_successes", positives},
                                          {"val_grasp_samples", result.split.val_grasps.size()},
                                          {"held_out_samples", result.split.held_out.size()},
                                          {"history", history}}
                               .dump();
      SaveEvaluatorModel(config.out_path, *net, info);
    }
  }
  return result;
}

std::vector<float> EvaluateSamples(GraspEvaluator& evaluator, const GraspDataset& data,
                                   std::span<const int> indices, std::span<const float> gripper_points_grasp,
                                   int batch_size) {
  if (batch_size < 1) throw std::invalid_argument("EvaluateSamples: batch_size must be >= 1");
  std::vector<float> quality(indices.size());
  CropBatch crops;
  crops.gripper_points_grasp.assign(gripper_points_grasp.begin(), gripper_points_grasp.end());
  const int p = data.points_per_crop;
  for (std::size_t begin = 0; begin < indices.size(); begin += batch_size) {
    const int nb = static_cast<int>(std::min<std::size_t>(batch_size, indices.size() - begin));
    crops.Resize(nb, p);
    for (int c = 0; c < nb; ++c) {
      const int s = indices[begin + c];
      const std::span<const float> crop = data.crop(s);
      std::copy(crop.begin(), crop.end(), crops.mutable_crop(c).begin());
      crops.num_points[c] = data.num_points[s];
      crops.num_closing_points[c] = data.num_closing_points[s];
    }
    evaluator.Evaluate(crops, std::span<float>(quality.data() + begin, nb));
  }
  return quality;
}

std::vector<std::uint8_t> LabelsOf(const GraspDataset& data, std::span<const int> indices) {
  std::vector<std::uint8_t> labels;
  labels.reserve(indices.size());
  for (int i : indices) labels.push_back(data.label[i]);
  return labels;
}

}  // namespace vfas::core::learned
