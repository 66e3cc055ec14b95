// bench_optimizer: time per optimiser iteration against Gaussian count and resolution (on the
// textured-planes test scene, densification off so the count stays fixed), split by stage, with
// the state's memory, the process's peak memory and the GPU memory held; with --replica, a
// Replica-scale run end to end (200 views at 640x480, 30000 iterations with densification up to
// 1M Gaussians); and, with --room (full build only), a default-length fit on the generated room
// (ground-truth P^s and masks, so the optimiser alone is measured) scored on held-out views, with
// and without the plane terms.
//
//   bench_optimizer [--json] [--device cpu|cuda|auto] [--counts 10000,100000,300000]
//                   [--sizes 160x120,320x240,640x480] [--iterations 10] [--sh-degree 3]
//                   [--replica] [--replica-views 200] [--replica-iterations 30000]
//                   [--replica-gaussians 1000000]
//                   [--room] [--room-iterations N] [--room-frames 60]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "framework/core/device.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/eval/field_metrics.h"
#include "framework/render/device_array.h"
#include "plugins/optimizer_ccgs/test_scene.h"
#include "plugins/optimizer_ccgs/trainer.h"
#if defined(CCGS_BENCH_ROOM)
#include "framework/eval/field_evaluation.h"
#include "framework/io/dataset.h"
#include "framework/synth/generate.h"
#endif

namespace {

using namespace ccgs;

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(item);
  return out;
}

using optim::testing::InputOf;

// Truth spacing of the test scene (its planes cover 21 m^2) so that the cloud (every other truth
// Gaussian) holds about `count` points.
float SpacingFor(std::int64_t count) { return static_cast<float>(std::sqrt(21.0 / (2.0 * count))); }

// Milliseconds per iteration of each stage over `iterations` profiled steps.
nlohmann::json StageSplit(const core::StageTimes& times, int iterations) {
  nlohmann::json r = nlohmann::json::object();
  for (const auto& [stage, seconds] : times.totals()) r[stage] = seconds * 1e3 / iterations;
  return r;
}

// Seconds per iteration (after two warm-up iterations) for `count` Gaussians at w x h, then the same
// number of profiled iterations for the per-stage split.
// The step is timed at SH degree `sh_degree` (the trainer skips ahead to where its schedule reaches
// it), the 16-d identity encoding rendered and differentiated.
nlohmann::json TimeConfig(core::Device device, std::int64_t count, int w, int h, int iterations, int sh_degree) {
  const auto scene = optim::testing::MakeTestScene(w, h, 4, SpacingFor(count), 0.005f, 7, device);
  optim::OptimizerOptions o;
  o.device = device.is_cuda() ? "cuda:" + std::to_string(device.index) : "cpu";
  o.iterations = 30000;  // rates and schedules of a long run; densification off to keep N fixed
  o.densify_from = o.densify_until = 0;
  o.max_initial_gaussians = count * 4;
  optim::Trainer trainer(o, InputOf(scene));
  trainer.SkipTo(sh_degree * o.ShIncreaseInterval());
  trainer.Step();
  trainer.Step();
  render::SynchronizeDevice(device);
  core::Timer timer;
  const std::clock_t cpu = std::clock();
  for (int i = 0; i < iterations; ++i) trainer.Step();
  render::SynchronizeDevice(device);
  const double per = timer.Seconds() / iterations;
  // Process CPU time over the thread count: what the wall time would be on idle cores (the wall
  // time itself is inflated when other work shares the machine).
  const double cpu_per = static_cast<double>(std::clock() - cpu) / CLOCKS_PER_SEC / iterations;
  core::StageTimes stages;
  trainer.set_profile(&stages);
  for (int i = 0; i < iterations; ++i) trainer.Step();
  trainer.set_profile(nullptr);
  nlohmann::json r;
  r["device"] = device.ToString();
  r["gaussians"] = trainer.gaussian_count();
  r["width"] = w;
  r["height"] = h;
  r["sh_degree"] = trainer.active_sh_degree();
  r["seconds_per_iteration"] = per;
  r["tile_entries"] = trainer.tile_entries();  // of the last view: the work the blend kernels walk
  r["ms_per_iteration_by_stage"] = StageSplit(stages, iterations);
  if (!device.is_cuda()) {
    r["cpu_seconds_per_iteration"] = cpu_per;
    r["cpu_seconds_per_iteration_per_thread"] = cpu_per / core::ThreadCount();
  }
  r["state_bytes"] = trainer.bytes();
  r["gpu_bytes_held"] = render::CudaBytesInUse();
  r["peak_memory_bytes_so_far"] = core::PeakMemoryBytes();
  return r;
}

// A Replica-scale run: `views` training views at 640x480, `iterations` iterations with the paper's
// schedules (densification until half-way) and up to `gaussians` Gaussians, timed end to end
// (trainer set-up, every step, the final field), with the GPU memory peak and the held-out PSNR of
// four views between the training cameras.
nlohmann::json ReplicaRun(core::Device device, int views, int iterations, std::int64_t gaussians) {
  core::Timer build;
  // Truth of `gaussians` Gaussians; the cloud holds every other one, densification doubles it.
  const auto scene = optim::testing::MakeTestScene(640, 480, views + 4, SpacingFor(gaussians / 2), 0.01f, 7, device);
  std::vector<sdk::Frame> train;
  std::vector<sdk::MaskSet> masks;
  std::vector<const sdk::Frame*> test;
  for (int v = 0; v < views + 4; ++v) {
    if (v % ((views + 4) / 4) == 1 && test.size() < 4) {
      test.push_back(&scene.frames[v]);
    } else {
      train.push_back(scene.frames[v]);
      masks.push_back(scene.masks[v]);
    }
  }
  const double scene_seconds = build.Seconds();
  optim::OptimizerOptions o;
  o.device = device.is_cuda() ? "cuda:" + std::to_string(device.index) : "cpu";
  o.iterations = iterations;
  o.max_initial_gaussians = gaussians;
  o.max_gaussians = gaussians;
  o.progress_interval = std::max(1, iterations / 10);
  sdk::OptimizationInput input;
  input.frames = train;
  input.masks = masks;
  input.cloud = &scene.cloud;
  render::ResetCudaPeakBytes();
  const std::int64_t gpu_before = render::CudaBytesInUse();
  core::Timer timer;
  sdk::GaussianField field;
  sdk::StageSummary summary;
  core::StageTimes stages;
  optim::RunOptimization(o, input,
                         [&](const sdk::ProgressEvent& e) {
                           std::fprintf(stderr, "replica: %lld/%lld iterations, %.0f Gaussians, %.1f s\n",
                                        static_cast<long long>(e.done), static_cast<long long>(e.total),
                                        e.figures.back().second, timer.Seconds());
                           return true;
                         },
                         &field, &summary, &stages);
  const double seconds = timer.Seconds();
  double psnr = 0;
  render::ForwardState state;
  render::DeviceArray<float> color(device);
  const render::GaussianParams params = render::ViewOf(field);
  // Held-out views rendered on the CPU from the final field (the host copy).
  for (const sdk::Frame* frame : test) {
    std::vector<float> rgb(frame->rgb.pixels.size());
    render::RenderOutputs out;
    out.color = rgb.data();
    render::Forward(core::Device{}, render::RenderCamera::FromSdk(frame->camera), params, {}, out, &state);
    psnr += eval::Psnr({frame->rgb.width, frame->rgb.height, 3, rgb.data()}, eval::ToFloatImage(frame->rgb)) /
            test.size();
  }
  nlohmann::json r;
  r["device"] = device.ToString();
  r["views"] = static_cast<int>(train.size());
  r["width"] = 640;
  r["height"] = 480;
  r["scene_build_seconds"] = scene_seconds;
  r["seconds_end_to_end"] = seconds;
  for (const auto& [k, v] : summary.figures) r["fit"][k] = v;
  r["gpu_peak_bytes"] = render::CudaPeakBytes() - gpu_before;
  // Seconds per stage over the whole run (the stages are timed by waiting for the device after
  // each, which adds a little to the end-to-end time).
  for (const auto& [stage, total] : stages.totals()) r["seconds_by_stage"][stage] = total;
  r["heldout_psnr"] = psnr;
  return r;
}

#if defined(CCGS_BENCH_ROOM)
nlohmann::json RoomFit(core::Device device, const io::Dataset& dataset, int iterations, bool planes) {
  const std::vector<sdk::Frame> frames = dataset.LoadFrames(io::Split::kTrain);
  std::vector<sdk::MaskSet> masks;
  for (int i : dataset.FrameIndices(io::Split::kTrain)) masks.push_back(dataset.LoadInstanceMasks(i));
  const sdk::SegmentedPointCloud cloud = dataset.LoadPointCloud();
  optim::OptimizerOptions o;
  o.device = device.is_cuda() ? "cuda:" + std::to_string(device.index) : "cpu";
  if (iterations > 0) o.iterations = iterations;
  o.plane_regularization = planes;
  o.split_projection = planes;
  sdk::OptimizationInput input;
  input.frames = frames;
  input.masks = masks;
  input.cloud = &cloud;
  sdk::GaussianField field;
  sdk::StageSummary summary;
  optim::RunOptimization(o, input, {}, &field, &summary);
  const auto evaluation = eval::EvaluateFieldOnDataset(field, dataset);
  nlohmann::json r;
  r["plane_terms"] = planes;
  for (const auto& [k, v] : summary.figures) r["fit"][k] = v;
  for (const auto& [k, v] : eval::FieldScoreFigures(evaluation.scores)) r["heldout"][k] = v;
  return r;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  bool json = false, room = false, replica = false;
  std::string counts = "10000,100000,300000", sizes = "160x120,320x240,640x480", device_spec = "cpu";
  int iterations = 10, sh_degree = 3, room_iterations = 0, room_frames = 60, replica_views = 200, replica_iterations = 30000;
  std::int64_t replica_gaussians = 1000000;
  std::string room_dir = "bench_optimizer_room";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_optimizer: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--json") json = true;
    else if (a == "--device") device_spec = next();
    else if (a == "--counts") counts = next();
    else if (a == "--sizes") sizes = next();
    else if (a == "--iterations") iterations = std::stoi(next());
    else if (a == "--sh-degree") sh_degree = std::stoi(next());
    else if (a == "--replica") replica = true;
    else if (a == "--replica-views") replica_views = std::stoi(next());
    else if (a == "--replica-iterations") replica_iterations = std::stoi(next());
    else if (a == "--replica-gaussians") replica_gaussians = std::stoll(next());
    else if (a == "--room") room = true;
    else if (a == "--room-iterations") room_iterations = std::stoi(next());
    else if (a == "--room-frames") room_frames = std::stoi(next());
    else if (a == "--room-dir") room_dir = next();
    else {
      std::fprintf(stderr, "bench_optimizer: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  core::Device device;
  try {
    device = core::ResolveDevice(device_spec);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_optimizer: %s\n", e.what());
    return 2;
  }
  nlohmann::json out;
  out["device"] = device.ToString();
  out["gpu"] = device.is_cuda() ? core::CudaDeviceName(device.index) : "";
  out["threads"] = core::ThreadCount();
  // Count sweep at 320x240, then the resolution sweep at the middle count (smallest first, so the
  // process peak after each entry is that entry's peak).
  const auto count_list = Split(counts);
  for (const auto& c : count_list) {
    out["by_count"].push_back(TimeConfig(device, std::stoll(c), 320, 240, iterations, sh_degree));
    if (!json) std::printf("%s\n", out["by_count"].back().dump().c_str());
  }
  if (!count_list.empty()) {
    const std::int64_t mid = std::stoll(count_list[count_list.size() / 2]);
    for (const auto& s : Split(sizes)) {
      int w = 0, h = 0;
      std::sscanf(s.c_str(), "%dx%d", &w, &h);
      out["by_resolution"].push_back(TimeConfig(device, mid, w, h, iterations, sh_degree));
      if (!json) std::printf("%s\n", out["by_resolution"].back().dump().c_str());
    }
  }
  if (replica) {
    out["replica"] = ReplicaRun(device, replica_views, replica_iterations, replica_gaussians);
    if (!json) std::printf("%s\n", out["replica"].dump().c_str());
  }
  if (room) {
#if defined(CCGS_BENCH_ROOM)
    synth::GenerateOptions g;
    g.frames = room_frames;
    g.width = 320;
    g.height = 240;
    synth::GenerateRoom(g, room_dir);
    io::DatasetOptions d;
    d.path = room_dir;
    d.test_every = 8;
    const auto dataset = io::OpenDataset(d);
    for (bool planes : {true, false}) {
      out["room"].push_back(RoomFit(device, *dataset, room_iterations, planes));
      if (!json) std::printf("%s\n", out["room"].back().dump().c_str());
    }
#else
    std::fprintf(stderr, "bench_optimizer: --room needs the full build (dataset and generator libraries)\n");
    return 2;
#endif
  }
  out["peak_memory_bytes"] = core::PeakMemoryBytes();
  out["gpu_peak_bytes"] = render::CudaPeakBytes();
  if (json) std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
