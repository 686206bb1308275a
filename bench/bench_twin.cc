// Figures of the twin: physics rate, wrist RGB-D rendering rate, scenario start-up time.

#include <cmath>
#include <string>

#include <benchmark/benchmark.h>

#include "app/process_memory.h"
#include "app/scenario.h"
#include "twin/sim_camera.h"
#include "twin/twin_scene.h"

namespace {

using vfas::twin::ObjectConfig;

const std::string kDefaultScenario = std::string(VFAS_SOURCE_DIR) + "/scenarios/default.yaml";

std::vector<ObjectConfig> FourObjects() {
  const char* models[4] = {"mug", "can", "cracker_box", "bowl"};
  const double xy[4][2] = {{0.45, 0.15}, {0.55, 0.0}, {0.5, -0.18}, {0.65, 0.12}};
  std::vector<ObjectConfig> objects(4);
  for (int i = 0; i < 4; ++i) {
    objects[i].name = models[i];
    objects[i].model = models[i];
    objects[i].T_world_object.translation() = Eigen::Vector3d(xy[i][0], xy[i][1], 0.0);
  }
  return objects;
}

// One 1 kHz physics step of the Panda (moving), the table and four objects.
void BM_PhysicsStep_PandaTable4Objects(benchmark::State& state) {
  vfas::twin::TwinScene scene({}, {}, {}, FourObjects());
  Eigen::VectorXd q = scene.robot().q();
  const Eigen::VectorXd q0 = q;
  std::int64_t step = 0;
  for (auto _ : state) {
    // a slow sweep of joints 1 and 4 so the arm is really moving
    const double t = static_cast<double>(step++) * scene.world().time_step_s();
    q[0] = q0[0] + 0.4 * std::sin(t);
    q[3] = q0[3] + 0.3 * std::sin(0.7 * t);
    scene.robot().CommandJointPositions(q);
    scene.world().Step();
  }
  state.counters["real_time_factor"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * scene.world().time_step_s(),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PhysicsStep_PandaTable4Objects)->Unit(benchmark::kMicrosecond);

// Render and read back the wrist camera's colour, depth and incidence at 640 x 480 (no noise model).
void BM_WristRgbdRenderReadback_640x480(benchmark::State& state) {
  vfas::twin::TwinScene scene({}, {}, {}, FourObjects());
  vfas::twin::SceneRenderer renderer(scene.world(), {});
  vfas::twin::WristCameraConfig config;
  vfas::twin::CameraView view;
  view.intrinsics = vfas::core::CameraIntrinsics::FromFieldOfView(640, 480, config.hfov_deg * M_PI / 180,
                                                                  config.vfov_deg * M_PI / 180);
  view.T_world_camera = scene.robot().T_world_link(config.frame);
  view.near_m = 0.035;
  view.far_m = 2.0;
  vfas::twin::RenderOutput out;
  for (auto _ : state) {
    renderer.Render(view, &out);
    benchmark::DoNotOptimize(out.depth.data);
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(renderer.description());
}
BENCHMARK(BM_WristRgbdRenderReadback_640x480)->Unit(benchmark::kMillisecond)->UseRealTime();

// A whole wrist frame as the loop gets it: render, read back, depth model, RgbdFrame.
void BM_WristCameraCapture_640x480(benchmark::State& state) {
  vfas::twin::TwinScene scene({}, {}, {}, FourObjects());
  vfas::twin::SceneRenderer renderer(scene.world(), {});
  vfas::twin::SimWristCamera camera(renderer, scene.world(), scene.robot(), {}, 1);
  for (auto _ : state) {
    vfas::core::RgbdFrame frame = camera.Capture();
    benchmark::DoNotOptimize(frame.depth.data);
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WristCameraCapture_640x480)->Unit(benchmark::kMillisecond)->UseRealTime();

// Parse the default scenario, build the twin from it, take the first physics step.
void BM_ScenarioLoadToFirstStep(benchmark::State& state) {
  for (auto _ : state) {
    const vfas::app::Scenario scenario = vfas::app::LoadScenario(kDefaultScenario);
    vfas::twin::TwinScene scene(scenario.physics, scenario.robot, scenario.table, scenario.objects);
    scene.world().Step();
    benchmark::DoNotOptimize(scene.world().time_s());
  }
}
BENCHMARK(BM_ScenarioLoadToFirstStep)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  vfas::app::KeepFreedMemoryInProcess();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
