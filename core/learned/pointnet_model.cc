#include "core/learned/pointnet_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>

#include <dlfcn.h>

#include <ATen/Parallel.h>
#include <nlohmann/json.hpp>

namespace vfas::core::learned {
namespace {

std::string ShapeString(c10::IntArrayRef sizes) {
  std::ostringstream s;
  s << "[";
  for (std::size_t i = 0; i < sizes.size(); ++i) s << (i ? ", " : "") << sizes[i];
  s << "]";
  return s.str();
}

[[noreturn]] void FileError(const std::filesystem::path& path, const std::string& problem) {
  throw std::runtime_error(path.string() + ": " + problem);
}

/// Throws std::invalid_argument (from `who`) unless the crops' buffers match their counts: crop
/// c's num_points[c] <= points_per_crop points inside points_xyz, whole gripper triples, and
/// `qualities` entries per crop when qualities >= 0.
void CheckCrops(const char* who, std::span<const float> points_xyz, int points_per_crop,
                std::span<const int> num_points, std::span<const float> gripper_xyz, long qualities) {
  const long crops = static_cast<long>(num_points.size());
  std::ostringstream s;
  if (points_per_crop < 0 || points_xyz.size() < static_cast<std::size_t>(crops) * points_per_crop * 3) {
    s << crops << " crops of " << points_per_crop << " points need " << 3 * crops * points_per_crop
      << " floats, got " << points_xyz.size();
  } else if (gripper_xyz.size() % 3 != 0) {
    s << "gripper floats " << gripper_xyz.size() << " must be a multiple of 3";
  } else if (qualities >= 0 && qualities != crops) {
    s << qualities << " qualities for " << crops << " crops";
  } else {
    for (long c = 0; c < crops; ++c) {
      if (num_points[c] < 0 || num_points[c] > points_per_crop) {
        s << "num_points[" << c << "] = " << num_points[c] << " outside [0, " << points_per_crop << "]";
        break;
      }
    }
  }
  if (!s.str().empty()) throw std::invalid_argument(std::string(who) + ": " + s.str());
}

/// A view of the first `rows` rows of `storage`.
torch::Tensor FirstRows(const torch::Tensor& storage, std::int64_t rows) {
  return storage.narrow(0, 0, rows);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// GroupedBatch

void GroupedBatch::Group(const PointNetEvaluatorConfig& config, std::span<const float> points_xyz,
                         int points_per_crop, std::span<const int> num_points,
                         std::span<const float> gripper_xyz) {
  CheckCrops("GroupedBatch::Group", points_xyz, points_per_crop, num_points, gripper_xyz, -1);
  const int crops = static_cast<int>(num_points.size());
  const SetAbstractionConfig& sa1 = config.sa1;
  const SetAbstractionConfig& sa2 = config.sa2;
  const std::int64_t c1 = sa1.mlp.back(), c2 = sa2.mlp.back();
  if (!(config == config_)) {
    config_ = config;
    capacity_ = 0;
  }
  if (crops > capacity_) {
    const std::int64_t b = crops;
    sa1_storage_ = torch::zeros({b * sa1.centres * sa1.neighbours, 4});
    sa2_storage_ = torch::zeros({b * sa2.centres * sa2.neighbours, 3 + c1});
    index_storage_ = torch::zeros({b * sa2.centres * sa2.neighbours}, torch::kInt64);
    global_storage_ = torch::zeros({b * sa2.centres, 3 + c2});
    capacity_ = crops;
  }
  num_crops_ = crops;
  sa1_input_ = FirstRows(sa1_storage_, static_cast<std::int64_t>(crops) * sa1.centres * sa1.neighbours);
  sa2_input_ = FirstRows(sa2_storage_, static_cast<std::int64_t>(crops) * sa2.centres * sa2.neighbours);
  sa2_index_ = FirstRows(index_storage_, static_cast<std::int64_t>(crops) * sa2.centres * sa2.neighbours);
  global_input_ = FirstRows(global_storage_, static_cast<std::int64_t>(crops) * sa2.centres);
  if (crops == 0) return;

  const int threads = at::get_num_threads();
  if (static_cast<int>(scratch_.size()) < threads) scratch_.resize(threads);
  float* sa1_data = sa1_storage_.data_ptr<float>();
  float* sa2_data = sa2_storage_.data_ptr<float>();
  std::int64_t* index_data = index_storage_.data_ptr<std::int64_t>();
  float* global_data = global_storage_.data_ptr<float>();
  const int num_gripper = static_cast<int>(gripper_xyz.size() / 3);
  // (crops) -> layer inputs, crop by crop on the intra-op threads
  at::parallel_for(0, crops, 1, [&](std::int64_t begin, std::int64_t end) {
    CropGroupingScratch& scratch = scratch_[at::get_thread_num()];
    for (std::int64_t c = begin; c < end; ++c) {
      CropGroupingOutput out;
      out.sa1_input = sa1_data + c * sa1.centres * sa1.neighbours * 4;
      out.sa2_input = sa2_data + c * sa2.centres * sa2.neighbours * (3 + c1);
      out.sa2_index = index_data + c * sa2.centres * sa2.neighbours;
      out.index_offset = c * sa1.centres;
      out.global_input = global_data + c * sa2.centres * (3 + c2);
      out.global_row_stride = static_cast<int>(3 + c2);
      GroupCrop(config, points_xyz.subspan(static_cast<std::size_t>(c) * points_per_crop * 3),
                num_points[c], gripper_xyz, num_gripper, &scratch, out);
    }
  });
}

// ---------------------------------------------------------------------------------------------
// PointNetEvaluatorNetImpl

PointNetEvaluatorNetImpl::PointNetEvaluatorNetImpl(const PointNetEvaluatorConfig& config)
    : config_(config) {
  config_.Validate();
  sa1_ = MakeMlp("sa1", 4, config_.sa1.mlp);
  sa2_ = MakeMlp("sa2", 3 + config_.sa1.mlp.back(), config_.sa2.mlp);
  global_ = MakeMlp("global", 3 + config_.sa2.mlp.back(), config_.global_mlp);
  head_ = MakeMlp("head", config_.global_mlp.back(), config_.head_mlp);
  const int head_out = config_.head_mlp.empty() ? config_.global_mlp.back() : config_.head_mlp.back();
  output_ = register_module("output", torch::nn::Linear(head_out, 1));
}

PointNetEvaluatorNetImpl::Mlp PointNetEvaluatorNetImpl::MakeMlp(const std::string& name, int in,
                                                                const std::vector<int>& widths) {
  Mlp mlp;
  for (std::size_t i = 0; i < widths.size(); ++i) {
    const std::string layer = name + "_" + std::to_string(i);
    mlp.linear.push_back(register_module(layer + "_linear", torch::nn::Linear(in, widths[i])));
    mlp.norm.push_back(register_module(layer + "_norm", torch::nn::BatchNorm1d(widths[i])));
    in = widths[i];
  }
  return mlp;
}

torch::Tensor PointNetEvaluatorNetImpl::RunMlp(Mlp& mlp, torch::Tensor x, double dropout) {
  for (std::size_t i = 0; i < mlp.linear.size(); ++i) {
    if (dropout > 0.0) x = torch::dropout(x, dropout, is_training());
    x = torch::relu(mlp.norm[i]->forward(mlp.linear[i]->forward(x)));
  }
  return x;
}

torch::Tensor PointNetEvaluatorNetImpl::forward(const GroupedBatch& batch) {
  const std::int64_t b = batch.num_crops();
  const SetAbstractionConfig& sa1 = config_.sa1;
  const SetAbstractionConfig& sa2 = config_.sa2;
  // level 1: shared MLP over the grouped points, max over each neighbourhood
  const torch::Tensor x1 = RunMlp(sa1_, batch.sa1_input(), 0.0);
  const torch::Tensor f1 = x1.view({b * sa1.centres, sa1.neighbours, -1}).amax(1);
  // level 2: (relative centre, level-1 feature) per grouped centre
  const torch::Tensor g2 =
      torch::cat({batch.sa2_input().narrow(1, 0, 3), f1.index_select(0, batch.sa2_index())}, 1);
  const torch::Tensor x2 = RunMlp(sa2_, g2, 0.0);
  const torch::Tensor f2 = x2.view({b * sa2.centres, sa2.neighbours, -1}).amax(1);
  // global: (absolute centre, level-2 feature), max over all centres
  const torch::Tensor g3 = torch::cat({batch.global_input().narrow(1, 0, 3), f2}, 1);
  const torch::Tensor f3 = RunMlp(global_, g3, 0.0).view({b, sa2.centres, -1}).amax(1);
  // head
  const torch::Tensor h = RunMlp(head_, f3, config_.head_dropout);
  return output_->forward(h).squeeze(1);
}

// ---------------------------------------------------------------------------------------------
// PointNetInference

namespace {

/// While alive, OpenBLAS (when it is the BLAS torch calls) runs on the calling thread only;
/// restores its thread count afterwards. Found at run time, so another BLAS is left alone.
class SingleThreadedBlas {
 public:
  SingleThreadedBlas() {
    static const auto set = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    static const auto get = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    if (set == nullptr || get == nullptr) return;
    set_ = set;
    previous_ = get();
    if (previous_ != 1) set_(1);
  }
  ~SingleThreadedBlas() {
    if (set_ != nullptr && previous_ != 1) set_(previous_);
  }
  SingleThreadedBlas(const SingleThreadedBlas&) = delete;
  SingleThreadedBlas& operator=(const SingleThreadedBlas&) = delete;

 private:
  void (*set_)(int) = nullptr;
  int previous_ = 1;
};

/// x[r, c] = max(x[r, c] + bias[c], 0) over a row-major [rows × cols] buffer (or without the
/// clamp when relu is false).
void AddBiasRelu(float* x, std::int64_t rows, std::int64_t cols, const float* bias, bool relu) {
  for (std::int64_t r = 0; r < rows; ++r) {
    float* row = x + r * cols;
    if (relu) {
      for (std::int64_t c = 0; c < cols; ++c) row[c] = std::max(row[c] + bias[c], 0.0f);
    } else {
      for (std::int64_t c = 0; c < cols; ++c) row[c] += bias[c];
    }
  }
}

/// out[g, c] = max over k < group of in[g · group + k, c]; rows of `cols` floats, out rows
/// `out_stride` floats apart.
void MaxPoolRows(const float* in, std::int64_t groups, std::int64_t group, std::int64_t cols, float* out,
                 std::int64_t out_stride) {
  for (std::int64_t g = 0; g < groups; ++g) {
    float* o = out + g * out_stride;
    const float* first = in + g * group * cols;
    std::copy(first, first + cols, o);
    for (std::int64_t k = 1; k < group; ++k) {
      const float* row = first + k * cols;
      for (std::int64_t c = 0; c < cols; ++c) o[c] = std::max(o[c], row[c]);
    }
  }
}

}  // namespace

PointNetInference::PointNetInference(const PointNetEvaluatorNetImpl& net) : config_(net.config()) {
  torch::NoGradGuard no_grad;
  sa1_ = FoldMlp(net.sa1());
  sa2_ = FoldMlp(net.sa2());
  global_ = FoldMlp(net.global());
  head_ = FoldMlp(net.head());
  const torch::nn::Linear& out = net.output();
  const torch::Tensor bias = out->bias.detach().contiguous();
  head_.push_back({out->weight.detach().t().contiguous().clone(),
                   std::vector<float>(bias.data_ptr<float>(), bias.data_ptr<float>() + bias.numel()), false});
  // level 2's first layer split into its offset rows and its feature rows
  const torch::Tensor& w0 = sa2_.front().weight_t;  // [3 + C1, W0]
  sa2_feature_weight_t_ = w0.narrow(0, 3, w0.size(0) - 3).contiguous();
  const torch::Tensor offset_rows = w0.narrow(0, 0, 3).contiguous();
  sa2_offset_weight_.assign(offset_rows.data_ptr<float>(), offset_rows.data_ptr<float>() + offset_rows.numel());
}

std::vector<PointNetInference::Layer> PointNetInference::FoldMlp(const PointNetEvaluatorNetImpl::Mlp& mlp) const {
  std::vector<Layer> layers;
  for (std::size_t i = 0; i < mlp.linear.size(); ++i) {
    const torch::nn::Linear& linear = mlp.linear[i];
    const torch::nn::BatchNorm1d& norm = mlp.norm[i];
    // y = s ⊙ (W x + b − μ) + β with s = γ / sqrt(σ² + ε)
    const torch::Tensor scale = norm->weight.detach() / torch::sqrt(norm->running_var + norm->options.eps());
    const torch::Tensor weight = linear->weight.detach() * scale.unsqueeze(1);
    const torch::Tensor bias =
        ((linear->bias.detach() - norm->running_mean) * scale + norm->bias.detach()).contiguous();
    layers.push_back({weight.t().contiguous(),
                      std::vector<float>(bias.data_ptr<float>(), bias.data_ptr<float>() + bias.numel()), true});
  }
  return layers;
}

PointNetInference::Workspace PointNetInference::MakeWorkspace() const {
  const SetAbstractionConfig& sa1 = config_.sa1;
  const SetAbstractionConfig& sa2 = config_.sa2;
  const auto outputs = [](const std::vector<Layer>& layers, std::int64_t rows) {
    std::vector<torch::Tensor> out;
    for (const Layer& layer : layers) out.push_back(torch::zeros({rows, layer.weight_t.size(1)}));
    return out;
  };
  Workspace w;
  const std::int64_t rows1 = static_cast<std::int64_t>(sa1.centres) * sa1.neighbours;
  const std::int64_t rows2 = static_cast<std::int64_t>(sa2.centres) * sa2.neighbours;
  w.sa1_input = torch::zeros({rows1, 4});
  w.sa2_input = torch::zeros({rows2, 3 + sa1.mlp.back()});
  w.global_input = torch::zeros({sa2.centres, 3 + sa2.mlp.back()});
  w.head_input = torch::zeros({1, config_.global_mlp.back()});
  w.sa1 = outputs(sa1_, rows1);
  w.sa2 = outputs(sa2_, rows2);
  w.global = outputs(global_, sa2.centres);
  w.head = outputs(head_, 1);
  w.sa2_index.resize(rows2);
  w.sa1_features = torch::zeros({sa1.centres, sa1.mlp.back()});
  w.sa2_projected = torch::zeros({sa1.centres, sa2_.front().weight_t.size(1)});
  return w;
}

float PointNetInference::RunCrop(Workspace& w) const {
  const SetAbstractionConfig& sa1 = config_.sa1;
  const SetAbstractionConfig& sa2 = config_.sa2;
  // (input, layers from `first`) -> the last layer's output, before its bias and ReLU when
  // `pooled` (they then come after the max: both commute with a per-channel max)
  const auto run = [](const std::vector<Layer>& layers, std::size_t first, const torch::Tensor& input,
                      std::vector<torch::Tensor>& out, bool pooled) {
    const torch::Tensor* x = &input;
    for (std::size_t i = first; i < layers.size(); ++i) {
      at::mm_out(out[i], *x, layers[i].weight_t);
      if (!pooled || i + 1 < layers.size()) {
        AddBiasRelu(out[i].data_ptr<float>(), out[i].size(0), out[i].size(1), layers[i].bias.data(), layers[i].relu);
      }
      x = &out[i];
    }
    return x->data_ptr<float>();
  };
  const std::int64_t c1 = sa1.mlp.back(), c2 = sa2.mlp.back(), c3 = config_.global_mlp.back();

  // level 1 -> pooled features of the level-1 centres
  const float* x1 = run(sa1_, 0, w.sa1_input, w.sa1, true);
  float* f1 = w.sa1_features.data_ptr<float>();
  MaxPoolRows(x1, sa1.centres, sa1.neighbours, c1, f1, c1);
  AddBiasRelu(f1, sa1.centres, c1, sa1_.back().bias.data(), true);

  // level 2, first layer: W [offset; feature] = W_o offset + (W_f feature), the second term
  // once per level-1 centre instead of once per grouped row
  at::mm_out(w.sa2_projected, w.sa1_features, sa2_feature_weight_t_);
  {
    const std::int64_t rows2 = static_cast<std::int64_t>(sa2.centres) * sa2.neighbours;
    const std::int64_t w0 = sa2_.front().weight_t.size(1);
    const float* projected = w.sa2_projected.data_ptr<float>();
    const float* offsets = w.sa2_input.data_ptr<float>();
    const float* wo = sa2_offset_weight_.data();
    const float* bias = sa2_.front().bias.data();
    const bool finish = sa2_.size() > 1;  // else bias and ReLU come after the pooling
    float* out = w.sa2.front().data_ptr<float>();
    for (std::int64_t r = 0; r < rows2; ++r) {
      const float* o = offsets + r * (3 + c1);
      const float* p = projected + w.sa2_index[r] * w0;
      float* y = out + r * w0;
      for (std::int64_t c = 0; c < w0; ++c) y[c] = p[c] + o[0] * wo[c] + o[1] * wo[w0 + c] + o[2] * wo[2 * w0 + c];
      if (finish) {
        for (std::int64_t c = 0; c < w0; ++c) y[c] = std::max(y[c] + bias[c], 0.0f);
      }
    }
  }
  const float* x2 = run(sa2_, 1, w.sa2.front(), w.sa2, true);
  float* g3 = w.global_input.data_ptr<float>();
  MaxPoolRows(x2, sa2.centres, sa2.neighbours, c2, g3 + 3, 3 + c2);
  for (int s = 0; s < sa2.centres; ++s) AddBiasRelu(g3 + s * (3 + c2) + 3, 1, c2, sa2_.back().bias.data(), true);

  // global -> head
  const float* x3 = run(global_, 0, w.global_input, w.global, true);
  float* h = w.head_input.data_ptr<float>();
  MaxPoolRows(x3, 1, sa2.centres, c3, h, c3);
  AddBiasRelu(h, 1, c3, global_.back().bias.data(), true);
  return *run(head_, 0, w.head_input, w.head, false);
}

void PointNetInference::Run(std::span<const float> points_xyz, int points_per_crop, std::span<const int> num_points,
                            std::span<const float> gripper_xyz, std::span<float> out_quality) {
  CheckCrops("PointNetInference::Run", points_xyz, points_per_crop, num_points, gripper_xyz,
             static_cast<long>(out_quality.size()));
  const int crops = static_cast<int>(num_points.size());
  if (crops == 0) return;
  torch::InferenceMode inference;
  const int threads = at::get_num_threads();
  while (static_cast<int>(workspaces_.size()) < threads) workspaces_.push_back(MakeWorkspace());
  const SingleThreadedBlas blas;
  const int num_gripper = static_cast<int>(gripper_xyz.size() / 3);
  const std::int64_t c2 = config_.sa2.mlp.back();
  // (crops) -> qualities, crop by crop on the intra-op threads
  at::parallel_for(0, crops, 1, [&](std::int64_t begin, std::int64_t end) {
    const torch::InferenceMode worker_inference;  // thread-local: the workspaces are inference tensors
    Workspace& w = workspaces_[at::get_thread_num()];
    for (std::int64_t c = begin; c < end; ++c) {
      CropGroupingOutput out;
      out.sa1_input = w.sa1_input.data_ptr<float>();
      out.sa2_input = w.sa2_input.data_ptr<float>();
      out.sa2_index = w.sa2_index.data();
      out.index_offset = 0;
      out.global_input = w.global_input.data_ptr<float>();
      out.global_row_stride = static_cast<int>(3 + c2);
      GroupCrop(config_, points_xyz.subspan(static_cast<std::size_t>(c) * points_per_crop * 3), num_points[c],
                gripper_xyz, num_gripper, &w.scratch, out);
      const float logit = RunCrop(w);
      out_quality[c] = 1.0f / (1.0f + std::exp(-logit));
    }
  });
}

// ---------------------------------------------------------------------------------------------
// PointNetGraspEvaluator

void PointNetGraspEvaluator::Evaluate(const CropBatch& crops, std::span<float> out_quality) {
  std::ostringstream s;
  if (out_quality.size() != static_cast<std::size_t>(crops.num_crops)) {
    s << "LearnedEvaluator::Evaluate: out_quality has " << out_quality.size() << " entries for "
      << crops.num_crops << " crops";
  } else if (crops.num_points.size() < static_cast<std::size_t>(crops.num_crops)) {
    s << "LearnedEvaluator::Evaluate: num_points has " << crops.num_points.size() << " entries for "
      << crops.num_crops << " crops";
  } else if (crops.num_gripper_points() != config().gripper_points) {
    s << "LearnedEvaluator::Evaluate: the batch carries " << crops.num_gripper_points()
      << " gripper points, the network was trained with " << config().gripper_points
      << " (PandaGripperSurfacePoints)";
  }
  if (!s.str().empty()) throw std::invalid_argument(s.str());
  inference_.Run(crops.points_grasp, crops.points_per_crop,
                 std::span<const int>(crops.num_points.data(), crops.num_crops), crops.gripper_points_grasp,
                 out_quality);
}

// ---------------------------------------------------------------------------------------------
// weights file

void SaveEvaluatorModel(const std::filesystem::path& path, const PointNetEvaluatorNetImpl& net,
                        const EvaluatorModelInfo& info) {
  if (!(info.config == net.config())) {
    throw std::invalid_argument("SaveEvaluatorModel: info.config differs from the network's");
  }
  torch::serialize::OutputArchive archive;
  archive.write("vfas_format", c10::IValue(std::string(kEvaluatorModelFormat)));
  archive.write("config", c10::IValue(info.config.ToJson()));
  archive.write("held_out_objects", c10::IValue(nlohmann::json(info.held_out_objects).dump()));
  archive.write("training", c10::IValue(info.training_json));
  for (const auto& p : net.named_parameters()) archive.write("param/" + p.key(), p.value().detach());
  for (const auto& b : net.named_buffers()) archive.write("buffer/" + b.key(), b.value().detach(), true);
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  try {
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
    archive.save_to(tmp.string());
    std::filesystem::rename(tmp, path);
  } catch (const c10::Error& e) {
    FileError(path, std::string("cannot write: ") + e.what_without_backtrace());
  } catch (const std::filesystem::filesystem_error& e) {
    FileError(path, std::string("cannot write: ") + e.what());
  }
}

PointNetEvaluatorNet LoadEvaluatorModel(const std::filesystem::path& path, EvaluatorModelInfo* info) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) FileError(path, "no such weights file");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string());
  } catch (const c10::Error& e) {
    FileError(path, std::string("not a readable weights archive (") + e.what_without_backtrace() + ")");
  }
  const auto read_string = [&](const std::string& key) {
    c10::IValue v;
    bool found = false;
    try {
      found = archive.try_read(key, v);
    } catch (const c10::Error&) {
      found = false;
    }
    if (!found || !v.isString()) FileError(path, "not a VFAS grasp-evaluator weights file (no string \"" + key + "\")");
    return v.toStringRef();
  };
  const std::string format = read_string("vfas_format");
  if (format != kEvaluatorModelFormat) {
    FileError(path, "format \"" + format + "\", expected \"" + kEvaluatorModelFormat + "\"");
  }
  EvaluatorModelInfo read_info;
  try {
    read_info.config = PointNetEvaluatorConfig::FromJson(read_string("config"));
  } catch (const std::invalid_argument& e) {
    FileError(path, std::string("bad architecture: ") + e.what());
  }
  try {
    read_info.held_out_objects =
        nlohmann::json::parse(read_string("held_out_objects")).get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception& e) {
    FileError(path, std::string("bad held_out_objects: ") + e.what());
  }
  read_info.training_json = read_string("training");

  PointNetEvaluatorNet net(read_info.config);
  torch::NoGradGuard no_grad;
  const auto load = [&](const std::string& key, torch::Tensor& target, bool is_buffer) {
    torch::Tensor t;
    bool found = false;
    try {
      found = archive.try_read(key, t, is_buffer);
    } catch (const c10::Error&) {
      found = false;
    }
    if (!found || !t.defined()) {
      FileError(path, "missing tensor " + key + " of the \"" + read_info.config.name + "\" architecture");
    }
    if (t.sizes() != target.sizes()) {
      FileError(path, "tensor " + key + " has shape " + ShapeString(t.sizes()) + ", the architecture needs " +
                          ShapeString(target.sizes()));
    }
    if (t.scalar_type() != target.scalar_type()) FileError(path, "tensor " + key + " has the wrong type");
    if (t.is_floating_point() && !torch::isfinite(t).all().item<bool>()) {
      FileError(path, "tensor " + key + " holds non-finite values");
    }
    target.copy_(t);
  };
  for (auto& p : net->named_parameters()) load("param/" + p.key(), p.value(), false);
  for (auto& b : net->named_buffers()) load("buffer/" + b.key(), b.value(), true);
  std::size_t expected = 4 + net->named_parameters().size() + net->named_buffers().size();
  if (archive.keys().size() != expected) {
    FileError(path, "holds " + std::to_string(archive.keys().size()) + " entries, the \"" +
                        read_info.config.name + "\" architecture has " + std::to_string(expected));
  }
  net->eval();
  if (info != nullptr) *info = std::move(read_info);
  return net;
}

}  // namespace vfas::core::learned
