#include "app/sim_runner.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "app/episode_runner.h"
#include "app/joint_script.h"
#include "app/summary_json.h"
#include "app/video.h"
#include "humansim/human_sim.h"
#include "humansim/judge.h"
#include "humansim/turntable.h"
#include "twin/sim_camera.h"

namespace vfas::app {

namespace {

std::vector<double> ToStd(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

void WriteFramePngs(const std::string& dir, int index, const cv::Mat& view_rgb, const core::RgbdFrame& wrist) {
  char name[64];
  auto path = [&](const char* kind, const char* ext) {
    std::snprintf(name, sizeof(name), "%s_%05d.%s", kind, index, ext);
    return (std::filesystem::path(dir) / name).string();
  };
  cv::Mat bgr;
  cv::cvtColor(view_rgb, bgr, cv::COLOR_RGB2BGR);
  bool ok = cv::imwrite(path("view", "png"), bgr);
  cv::cvtColor(wrist.color, bgr, cv::COLOR_RGB2BGR);
  ok = ok && cv::imwrite(path("wrist_rgb", "png"), bgr);
  cv::Mat depth_mm;
  wrist.depth.convertTo(depth_mm, CV_16UC1, 1000.0);
  ok = ok && cv::imwrite(path("wrist_depth", "png"), depth_mm);
  if (!ok) throw std::runtime_error("cannot write frames to '" + dir + "'");
}

}  // namespace

nlohmann::json RunSim(const Scenario& scenario, const SimOptions& options) {
  const double duration_s = options.duration_s.value_or(scenario.duration_s);
  const std::uint64_t seed = options.seed.value_or(scenario.seed);
  if (!(std::isfinite(duration_s) && duration_s > 0.0)) {
    throw std::invalid_argument("duration must be positive, got " + std::to_string(duration_s));
  }
  if (!options.frames_dir.empty()) std::filesystem::create_directories(options.frames_dir);
  const bool render = !options.video_path.empty() || !options.frames_dir.empty();

  const auto wall_start = std::chrono::steady_clock::now();
  EpisodeScene episode(scenario, duration_s, seed);
  twin::SimWorld& world = episode.world();
  twin::SimRobot& robot = episode.robot();
  const JointScriptPlayer player(world, scenario.trajectory, robot, robot.gripper());
  humansim::Turntable* turntable = episode.turntable();
  humansim::HumanSim* human = episode.human();
  humansim::EpisodeJudge* judge = episode.judge();

  std::unique_ptr<twin::SceneRenderer> renderer;
  std::unique_ptr<twin::SimWristCamera> wrist;
  std::unique_ptr<Mp4Writer> video;
  twin::CameraView view;
  if (render) {
    renderer = std::make_unique<twin::SceneRenderer>(world, scenario.render);
    wrist = std::make_unique<twin::SimWristCamera>(*renderer, world, robot, scenario.wrist_camera, seed);
    view = twin::MakeViewCamera(scenario.view_camera);
    if (!options.video_path.empty()) video = std::make_unique<Mp4Writer>(options.video_path, scenario.output.video_fps);
    spdlog::info("rendering with {}", renderer->description());
  }

  std::vector<Eigen::Isometry3d> start_poses;
  for (const auto& o : world.objects()) start_poses.push_back(o->T_world_object());

  const auto steps = static_cast<std::int64_t>(std::llround(duration_s / world.time_step_s()));
  const double frame_period_s = 1.0 / scenario.output.video_fps;
  std::int64_t next_frame = 0;
  int frames = 0;
  twin::RenderOutput view_out;
  double physics_wall_s = 0.0;
  for (std::int64_t i = 0; i <= steps; ++i) {
    if (render && world.time_s() + 1e-9 >= static_cast<double>(next_frame) * frame_period_s) {
      ++next_frame;
      const core::RgbdFrame frame = wrist->Capture();
      renderer->Render(view, &view_out);
      if (video) {
        video->Write(ComposePanels({{view_out.color, "third person"},
                                    {frame.color, "wrist RGB"},
                                    {ColorizeDepth(frame.depth, scenario.wrist_camera.max_range_m), "wrist depth", true}},
                                   480, world.time_s()));
      }
      if (!options.frames_dir.empty()) WriteFramePngs(options.frames_dir, frames, view_out.color, frame);
      ++frames;
    }
    if (i == steps) break;
    const auto t0 = std::chrono::steady_clock::now();
    episode.Step();
    physics_wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  nlohmann::json summary;
  summary["scenario"] = scenario.name;
  summary["seed"] = seed;
  summary["simulated_s"] = world.time_s();
  summary["steps"] = world.step_count();
  summary["wall_s"] = wall_s;
  summary["physics_real_time_factor"] = physics_wall_s > 0 ? world.time_s() / physics_wall_s : 0.0;
  const core::JointState state = robot.ReadState();
  summary["robot"] = {{"joints", robot.arm_joint_names()},
                      {"q", ToStd(state.q)},
                      {"qd", ToStd(state.qd)},
                      {"tcp", PoseJson(robot.T_base_link("panda_hand_tcp"))}};
  const core::GripperState g = robot.gripper().ReadState();
  summary["gripper"] = {{"width_m", g.width_m}, {"is_grasped", g.is_grasped}};
  nlohmann::json objects = nlohmann::json::array();
  for (size_t k = 0; k < world.objects().size(); ++k) {
    const auto& o = world.objects()[k];
    const Eigen::Isometry3d T = o->T_world_object();
    nlohmann::json j = PoseJson(T);
    j["name"] = o->name();
    j["moved_m"] = (T.translation() - start_poses[k].translation()).norm();
    objects.push_back(j);
  }
  summary["objects"] = objects;
  summary["frames"] = frames;
  if (renderer) summary["renderer"] = renderer->description();
  if (judge) summary["judge"] = JudgeJson(judge->result());
  if (human) {
    summary["human"] = {{"participant", scenario.human->participant},
                        {"released", human->released()},
                        {"release_time_s", human->release_time_s() ? nlohmann::json(*human->release_time_s()) : nlohmann::json()}};
  }
  if (turntable) {
    summary["turntable"] = {{"angle_rad", turntable->angle_rad()}, {"goal_angle_rad", turntable->goal_angle_rad()}};
  }
  if (video) summary["video"] = options.video_path;
  if (!options.json_path.empty()) WriteSummaryJson(options.json_path, summary);
  return summary;
}

}  // namespace vfas::app
