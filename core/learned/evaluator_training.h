#pragma once

/// @file
/// Training and evaluation of the learned grasp evaluator on a GraspDataset
/// (core/grasp_dataset.h): the split by object, the training loop behind `vfas train`, and the
/// batched scoring of dataset samples by any GraspEvaluator behind `vfas eval-evaluator`.
/// Torch-free header.
///
/// Training: Adam with a cosine learning-rate decay; binary cross-entropy on the logit with
/// class weights N / (2 N_class) (class balancing); each sample augmented afresh every epoch by
/// dropping a uniform random share in [0, max_point_dropout] of its points and adding
/// N(0, point_noise_m) to every coordinate (FACTS.md §1: 2 mm); torch's global generator is
/// seeded with `seed` (weight initialisation, dropout), every other draw uses a generator seeded
/// from it, so a run is reproducible on the same machine and thread count.

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <span>
#include <string>
#include <vector>

#include "core/grasp_dataset.h"
#include "core/grasp_evaluator.h"
#include "core/learned/evaluator_metrics.h"
#include "core/learned/pointnet_config.h"

namespace vfas::core::learned {

/// Which samples train and which validate.
struct ObjectSplit {
  std::vector<std::string> held_out_objects;  ///< by name, in the order drawn
  std::vector<int> train;         ///< samples of the other objects used for training
  std::vector<int> val_grasps;    ///< held-out grasps of the training objects
  std::vector<int> held_out;      ///< every sample of the held-out objects
};

/// Draws `num_held_out_objects` objects (from the names in sorted order, by `seed`) whose samples
/// are all held out, and a `val_grasp_fraction` share of the other objects' samples (by `seed`).
/// The same dataset, count and seed give the same split whatever the shard order. Throws
/// std::invalid_argument when num_held_out_objects is negative or not below the number of
/// objects that have samples, or val_grasp_fraction is outside [0, 1).
ObjectSplit SplitByObject(const GraspDataset& data, int num_held_out_objects, double val_grasp_fraction,
                          std::uint64_t seed);

/// The samples of the named objects, in dataset order (names not in the dataset match nothing).
std::vector<int> SamplesOfObjects(const GraspDataset& data, std::span<const std::string> names);

/// Settings of TrainEvaluator.
struct EvaluatorTrainingConfig {
  PointNetEvaluatorConfig arch = PointNetEvaluatorConfig::Small();
  int epochs = 10;
  int batch_size = 32;
  double learning_rate = 1e-3;         ///< Adam's, at the start
  double final_learning_rate = 5e-5;   ///< reached by the cosine decay at the last batch
  double weight_decay = 1e-5;          ///< Adam's L2 term
  std::uint64_t seed = 1;
  int held_out_objects = 2;            ///< objects kept out of training
  double val_grasp_fraction = 0.1;     ///< of the training objects' samples, for validation
  double point_noise_m = 0.002;        ///< σ of the per-coordinate Gaussian noise, m
  double max_point_dropout = 0.3;      ///< largest share of a crop's points dropped
  int log_every_batches = 50;          ///< a progress line every this many batches (0: none)
  /// torch intra-op threads (process-wide; 0 keeps torch's). The matrix products run on the
  /// BLAS's own threads whatever this is (OpenBLAS: one per core), and torch's OpenMP workers
  /// spin while they do: on the 2-core machine 1 trained at ~85 samples/s, 2 at ~18.
  int num_threads = 1;
  /// Weights to start from (fine-tuning, e.g. on relabelled data; empty: a fresh
  /// initialisation). The file's architecture must be `arch`.
  std::filesystem::path init_path;
  /// Written after every epoch (the latest model; empty: not written).
  std::filesystem::path out_path;
  /// Provenance stored in the weights file under "command" (e.g. the command line).
  std::string command;

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// One epoch's figures.
struct EpochStats {
  int epoch = 0;                ///< 1-based
  double train_loss = 0.0;      ///< mean weighted loss over the epoch's batches
  double train_accuracy = 0.0;  ///< on the augmented training samples, threshold 0.5
  BinaryMetrics val_grasps;     ///< held-out grasps of the training objects
  BinaryMetrics held_out;       ///< the held-out objects (reported only, never used to choose)
  double seconds = 0.0;         ///< wall time of the epoch, validation included
  double samples_per_s = 0.0;   ///< training samples per second
};

struct TrainingResult {
  ObjectSplit split;
  std::vector<EpochStats> epochs;
};

/// Trains a network of config.arch on `data` and writes it to config.out_path after every epoch
/// (with the split's held-out objects and the epoch figures). `log` (may be null) gets a
/// progress line every log_every_batches batches — epoch, batch, loss, accuracy, learning rate,
/// samples/s — and a summary per epoch. Throws std::invalid_argument for a bad config or a
/// training set without both classes; std::runtime_error when writing fails.
TrainingResult TrainEvaluator(const GraspDataset& data, const EvaluatorTrainingConfig& config,
                              std::ostream* log);

/// Qualities of the listed samples by `evaluator`, batch_size crops at a time: each batch is a
/// CropBatch of the samples' points, num_points and num_closing_points with `gripper_points_grasp`
/// (x y z triples, grasp frame, m) as its gripper cloud. @pre batch_size >= 1
std::vector<float> EvaluateSamples(GraspEvaluator& evaluator, const GraspDataset& data,
                                   std::span<const int> indices, std::span<const float> gripper_points_grasp,
                                   int batch_size = 64);

/// The labels of the listed samples.
std::vector<std::uint8_t> LabelsOf(const GraspDataset& data, std::span<const int> indices);

}  // namespace vfas::core::learned
