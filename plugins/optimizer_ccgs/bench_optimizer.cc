// bench_optimizer: time per optimiser iteration against Gaussian count and resolution (on the
// textured-planes test scene, densification off so the count stays fixed), split by stage, with
// the state's memory, the process's peak memory and the GPU memory held; with --replica, a
// Replica-scale run end to end (200 views at 640x480, 30000 iterations with densification up to
// 1M Gaussians); and, with --room (full build only), a default-length fit on the generated room
// (ground-truth P^s and masks, so the optimiser alone is measured) scored on held-out views, with
// and without the plane terms (with --room-depth-weight W: with the plane terms, with and without
// a depth loss of weight W). With --field and --cameras, the same step is timed on a user's field
// (a 3DGS PLY with or without identity columns) from its own cameras (a JSON camera list, see
// framework/scene/camera_list.h): the trainer starts from the field's Gaussians, the training
// images are the field's own renders from those cameras and the masks the labels of the nearest
// Gaussian centre at each pixel, so the step does the work of a late training step on that field.
//
//   bench_optimizer [--json] [--threads N] [--device cpu|cuda|auto] [--counts 10000,100000,300000]
//                   [--sizes 160x120,320x240,640x480] [--iterations 10] [--sh-degree 3]
//                   [--replica] [--replica-views 200] [--replica-iterations 30000]
//                   [--replica-gaussians 1000000]
//                   [--room] [--room-iterations N] [--room-frames 60] [--room-depth-weight W]
//                   [--field FIELD.ply --cameras CAMERAS.json]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>
#include <map>
#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "framework/core/command_line.h"
#include "framework/core/device.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/eval/field_metrics.h"
#include "framework/render/device_array.h"
#include "framework/scene/camera_list.h"
#include "framework/scene/field_ply.h"
#include "plugins/optimizer_ccgs/test_scene.h"
#include "plugins/optimizer_ccgs/trainer.h"
#if defined(CCGS_BENCH_ROOM)
#include "framework/eval/field_evaluation.h"
#include "framework/io/dataset.h"
#include "framework/synth/generate.h"
#endif

namespace {

using namespace ccgs;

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
// Seconds per iteration (after two warm-up iterations) of `trainer`, then the same number of
// profiled iterations for the per-stage split, at the SH degree `sh_degree` (the trainer skips
// ahead to where its schedule reaches it).
nlohmann::json TimeSteps(core::Device device, optim::Trainer& trainer, const optim::OptimizerOptions& o,
                         int iterations, int sh_degree) {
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
  r["sh_degree"] = trainer.active_sh_degree();
  r["identity_dim"] = trainer.state().field.identity_dim;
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

optim::OptimizerOptions BenchOptions(core::Device device, std::int64_t count) {
  optim::OptimizerOptions o;
  o.device = device.is_cuda() ? "cuda:" + std::to_string(device.index) : "cpu";
  o.iterations = 30000;  // rates and schedules of a long run; densification off to keep N fixed
  o.densify_from = o.densify_until = 0;
  o.max_initial_gaussians = count * 4;
  return o;
}

// The step for `count` Gaussians at w x h on the textured-planes test scene.
nlohmann::json TimeConfig(core::Device device, std::int64_t count, int w, int h, int iterations, int sh_degree) {
  const auto scene = optim::testing::MakeTestScene(w, h, 4, SpacingFor(count), 0.005f, 7, device);
  const optim::OptimizerOptions o = BenchOptions(device, count);
  optim::Trainer trainer(o, InputOf(scene));
  nlohmann::json r = TimeSteps(device, trainer, o, iterations, sh_degree);
  r["width"] = w;
  r["height"] = h;
  return r;
}

// The labels of the Gaussian centre nearest the camera at each pixel (centres behind the camera or
// off the image, and Gaussians of opacity below 1/2, leave no mark): masks of the field's objects
// as the view sees them.
sdk::MaskSet MasksOfField(const sdk::GaussianField& field, const sdk::Camera& camera, sdk::frame_t frame) {
  const render::RenderCamera c = render::RenderCamera::FromSdk(camera);
  sdk::MaskSet m;
  m.frame = frame;
  m.labels = sdk::LabelImage(c.width, c.height, 1, sdk::kNoObject);
  std::vector<float> nearest(m.labels.pixel_count(), std::numeric_limits<float>::infinity());
  const auto& R = c.world_to_camera;
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (field.opacity_logits[i] < 0 || i >= field.labels.size()) continue;
    const float* p = &field.means[3 * i];
    const float z = R[8] * p[0] + R[9] * p[1] + R[10] * p[2] + R[11];
    if (z < c.near_plane) continue;
    const float x = (R[0] * p[0] + R[1] * p[1] + R[2] * p[2] + R[3]) / z * c.fx + c.cx;
    const float y = (R[4] * p[0] + R[5] * p[1] + R[6] * p[2] + R[7]) / z * c.fy + c.cy;
    const int px = static_cast<int>(std::lround(x)), py = static_cast<int>(std::lround(y));
    if (px < 0 || py < 0 || px >= c.width || py >= c.height) continue;
    const std::size_t at = static_cast<std::size_t>(py) * c.width + px;
    if (z < nearest[at]) {
      nearest[at] = z;
      m.labels.pixels[at] = field.labels[i];
    }
  }
  std::map<sdk::label_t, std::int64_t> areas;
  for (const sdk::label_t l : m.labels.pixels)
    if (l != sdk::kNoObject) ++areas[l];
  for (const auto& [id, area] : areas) m.masks.push_back({id, 1.0f, area});
  return m;
}

// The step on a user's field from its own cameras (see the top of the file).
nlohmann::json TimeField(core::Device device, const std::string& field_path, const std::string& cameras_path,
                         int iterations) {
  const sdk::GaussianField field = scene::ReadFieldPly(field_path);
  const std::vector<sdk::Camera> cameras = scene::ReadCameraList(cameras_path);
  const std::int64_t n = static_cast<std::int64_t>(field.size());
  CCGS_CHECK_INPUT(n > 0, field_path << ": the field has no Gaussians");
  // P^s of the field's own centres, colours and labels: the trainer starts one Gaussian per point
  // in this order, whose parameters are then replaced by the field's.
  sdk::SegmentedPointCloud cloud;
  cloud.xyz = field.means;
  cloud.labels = field.labels;
  cloud.rgb.resize(static_cast<std::size_t>(n) * 3);
  const int k = field.sh_coefficients();
  for (std::int64_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const float v = 0.5f + 0.28209479f * field.sh[static_cast<std::size_t>(i) * k * 3 + c];
      cloud.rgb[3 * i + c] = static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(v, 0.0f, 1.0f)));
    }
  // Training views: the field's renders (on the CPU back end, once) and its masks.
  std::vector<sdk::Frame> frames(cameras.size());
  std::vector<sdk::MaskSet> masks(cameras.size());
  const render::GaussianParams params = render::ViewOf(field);
  render::ForwardState state;
  for (std::size_t v = 0; v < cameras.size(); ++v) {
    const sdk::Camera& cam = cameras[v];
    std::vector<float> rgb(static_cast<std::size_t>(cam.width) * cam.height * 3);
    render::RenderOutputs out;
    out.color = rgb.data();
    render::Forward(core::Device{}, render::RenderCamera::FromSdk(cam), params, {}, out, &state);
    sdk::Frame& f = frames[v];
    f.index = static_cast<sdk::frame_t>(v);
    f.name = "view_" + std::to_string(v);
    f.camera = cam;
    f.rgb = sdk::ImageRgb8(cam.width, cam.height, 3);
    for (std::size_t i = 0; i < rgb.size(); ++i)
      f.rgb.pixels[i] = static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(rgb[i], 0.0f, 1.0f)));
    masks[v] = MasksOfField(field, cam, f.index);
  }
  optim::OptimizerOptions o = BenchOptions(device, n);
  o.sh_degree = field.sh_degree;
  if (!field.identity.empty()) o.identity_dim = field.identity_dim;
  sdk::OptimizationInput input;
  input.frames = frames;
  input.masks = masks;
  input.cloud = &cloud;
  optim::Trainer trainer(o, input);
  CCGS_CHECK(trainer.gaussian_count() == n,
             field_path << ": the trainer started " << trainer.gaussian_count() << " Gaussians for the field's " << n);
  sdk::GaussianField& start = trainer.mutable_state().field;
  start.means = field.means;
  start.log_scales = field.log_scales;
  start.rotations = field.rotations;
  start.opacity_logits = field.opacity_logits;
  start.sh = field.sh;
  if (!field.identity.empty()) start.identity = field.identity;
  nlohmann::json r = TimeSteps(device, trainer, o, iterations, field.sh_degree);
  r["field"] = field_path;
  r["views"] = static_cast<int>(cameras.size());
  r["width"] = cameras.back().width;  // of the last view, whose tile entries are reported
  r["height"] = cameras.back().height;
  r["identity_from_field"] = !field.identity.empty();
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
nlohmann::json RoomFit(core::Device device, const io::Dataset& dataset, int iterations, bool planes,
                       double depth_weight) {
  const std::vector<sdk::Frame> frames = dataset.LoadFrames(io::Split::kTrain);
  std::vector<sdk::MaskSet> masks;
  for (int i : dataset.FrameIndices(io::Split::kTrain)) masks.push_back(dataset.LoadInstanceMasks(i));
  const sdk::SegmentedPointCloud cloud = dataset.LoadPointCloud();
  optim::OptimizerOptions o;
  o.device = device.is_cuda() ? "cuda:" + std::to_string(device.index) : "cpu";
  if (iterations > 0) o.iterations = iterations;
  o.plane_regularization = planes;
  o.split_projection = planes;
  o.depth_weight = depth_weight;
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
  r["depth_weight"] = depth_weight;
  for (const auto& [k, v] : summary.figures) r["fit"][k] = v;
  for (const auto& [k, v] : eval::FieldScoreFigures(evaluation.scores)) r["heldout"][k] = v;
  return r;
}
#endif

}  // namespace

constexpr const char* kUsage =
    "usage: bench_optimizer [--json] [--threads N] [--device cpu|cuda|auto] [--counts a,b,..] [--sizes WxH,..] [--iterations N]\n"
    "                       [--sh-degree 0..3] [--replica] [--replica-views V] [--replica-iterations N]\n"
    "                       [--replica-gaussians N] [--room] [--room-iterations N] [--room-frames F]\n"
    "                       [--room-dir DIR] [--room-depth-weight W] [--field FIELD.ply --cameras CAMERAS.json]\n";

int main(int argc, char** argv) {
  core::BenchmarkFlags flags;
  bool room = false, replica = false;
  std::vector<long long> counts = {10000, 100000, 300000};
  std::vector<core::ImageSize> sizes = {{160, 120}, {320, 240}, {640, 480}};
  int iterations = 10, sh_degree = 3, room_iterations = 0, room_frames = 60, replica_views = 200, replica_iterations = 30000;
  double room_depth_weight = -1;  // < 0: compare the plane terms instead
  std::int64_t replica_gaussians = 1000000;
  std::string room_dir = "bench_optimizer_room";
  try {
    const bool parsed = flags.Parse(argc, argv, [&](core::CommandLine& line) {
      if (line.Is("--counts")) {
        counts = line.IntegerList(1);
      } else if (line.Is("--sizes")) {
        sizes = line.SizeList();
      } else if (line.Is("--iterations")) {
        iterations = static_cast<int>(line.Integer(1, 100000000));
      } else if (line.Is("--sh-degree")) {
        sh_degree = static_cast<int>(line.Integer(0, 3));
      } else if (line.Is("--replica")) {
        replica = true;
      } else if (line.Is("--replica-views")) {
        replica_views = static_cast<int>(line.Integer(1, 100000));
      } else if (line.Is("--replica-iterations")) {
        replica_iterations = static_cast<int>(line.Integer(1, 100000000));
      } else if (line.Is("--replica-gaussians")) {
        replica_gaussians = line.Integer(1);
      } else if (line.Is("--room")) {
        room = true;
      } else if (line.Is("--room-iterations")) {
        room_iterations = static_cast<int>(line.Integer(0, 100000000));
      } else if (line.Is("--room-frames")) {
        room_frames = static_cast<int>(line.Integer(2, 100000));
      } else if (line.Is("--room-dir")) {
        room_dir = line.Text();
      } else if (line.Is("--room-depth-weight")) {
        room_depth_weight = line.Number(0, 1e6);
      } else {
        line.Unknown();
      }
    });
    if (!parsed) {
      std::fputs(kUsage, stdout);
      return 0;
    }
  } catch (const core::UsageError& e) {
    std::fprintf(stderr, "bench_optimizer: %s\n%s", e.what(), kUsage);
    return 2;
  }
  if (flags.threads > 0) core::SetThreadCount(flags.threads);
  const bool json = flags.json;
  const std::string& device_spec = flags.device;
  const std::string& field_path = flags.field;
  const std::string& cameras_path = flags.cameras;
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
  if (!field_path.empty()) {
    try {
      out["field"] = TimeField(device, field_path, cameras_path, iterations);
    } catch (const InputError& e) {
      std::fprintf(stderr, "bench_optimizer: %s\n", e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_optimizer: %s\n", e.what());
      return 1;
    }
    if (!json) std::printf("%s\n", out["field"].dump().c_str());
    counts.clear();  // the field alone
  }
  // Count sweep at 320x240, then the resolution sweep at the middle count (smallest first, so the
  // process peak after each entry is that entry's peak).
  for (const long long c : counts) {
    out["by_count"].push_back(TimeConfig(device, c, 320, 240, iterations, sh_degree));
    if (!json) std::printf("%s\n", out["by_count"].back().dump().c_str());
  }
  if (!counts.empty()) {
    const std::int64_t mid = counts[counts.size() / 2];
    for (const core::ImageSize& size : sizes) {
      out["by_resolution"].push_back(TimeConfig(device, mid, size.width, size.height, iterations, sh_degree));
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
    const auto fit = [&](bool planes, double depth_weight) {
      out["room"].push_back(RoomFit(device, *dataset, room_iterations, planes, depth_weight));
      if (!json) std::printf("%s\n", out["room"].back().dump().c_str());
    };
    if (room_depth_weight < 0) {
      for (bool planes : {true, false}) fit(planes, 0.0);
    } else {
      for (double depth_weight : {0.0, room_depth_weight}) fit(true, depth_weight);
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
