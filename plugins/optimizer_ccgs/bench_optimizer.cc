// bench_optimizer: time per optimiser iteration against Gaussian count and resolution (on the
// textured-planes test scene, densification off so the count stays fixed), the state's memory and
// the process's peak memory; and, with --room, a full default-length fit on the generated room
// (ground-truth P^s and masks, so the optimiser alone is measured) scored on held-out views, with
// and without the plane terms.
//
//   bench_optimizer [--json] [--counts 10000,100000,300000] [--sizes 160x120,320x240,640x480]
//                   [--iterations 10] [--room] [--room-iterations N] [--room-frames 60]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/eval/field_evaluation.h"
#include "framework/io/dataset.h"
#include "framework/synth/generate.h"
#include "plugins/optimizer_ccgs/test_scene.h"
#include "plugins/optimizer_ccgs/trainer.h"

namespace {

using namespace ccgs;

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(item);
  return out;
}

// Seconds per iteration (after two warm-up iterations) for `count` Gaussians at w x h.
nlohmann::json TimeConfig(std::int64_t count, int w, int h, int iterations) {
  // The scene's planes cover 21 m^2; truth spacing so that the cloud (every other truth Gaussian)
  // holds about `count` points.
  const float spacing = static_cast<float>(std::sqrt(21.0 / (2.0 * count)));
  const auto scene = optim::testing::MakeTestScene(w, h, 4, spacing, 0.005f);
  sdk::OptimizationInput input;
  input.frames = scene.frames;
  input.masks = scene.masks;
  input.cloud = &scene.cloud;
  optim::OptimizerOptions o;
  o.iterations = 30000;  // rates and schedules of a long run; densification off to keep N fixed
  o.densify_from = o.densify_until = 0;
  o.max_initial_gaussians = count * 4;
  optim::Trainer trainer(o, input);
  trainer.Step();
  trainer.Step();
  core::Timer timer;
  const std::clock_t cpu = std::clock();
  for (int i = 0; i < iterations; ++i) trainer.Step();
  const double per = timer.Seconds() / iterations;
  // Process CPU time over the thread count: what the wall time would be on idle cores (the wall
  // time itself is inflated when other work shares the machine).
  const double cpu_per = static_cast<double>(std::clock() - cpu) / CLOCKS_PER_SEC / iterations;
  nlohmann::json r;
  r["gaussians"] = trainer.gaussian_count();
  r["width"] = w;
  r["height"] = h;
  r["seconds_per_iteration"] = per;
  r["cpu_seconds_per_iteration"] = cpu_per;
  r["cpu_seconds_per_iteration_per_thread"] = cpu_per / core::ThreadCount();
  r["state_bytes"] = trainer.bytes();
  r["peak_memory_bytes_so_far"] = core::PeakMemoryBytes();
  return r;
}

nlohmann::json RoomFit(const std::string& dir, const io::Dataset& dataset, int iterations, bool planes) {
  const std::vector<sdk::Frame> frames = dataset.LoadFrames(io::Split::kTrain);
  std::vector<sdk::MaskSet> masks;
  for (int i : dataset.FrameIndices(io::Split::kTrain)) masks.push_back(dataset.LoadInstanceMasks(i));
  const sdk::SegmentedPointCloud cloud = dataset.LoadPointCloud();
  optim::OptimizerOptions o;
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

}  // namespace

int main(int argc, char** argv) {
  bool json = false, room = false;
  std::string counts = "10000,100000,300000", sizes = "160x120,320x240,640x480";
  int iterations = 10, room_iterations = 0, room_frames = 60;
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
    else if (a == "--counts") counts = next();
    else if (a == "--sizes") sizes = next();
    else if (a == "--iterations") iterations = std::stoi(next());
    else if (a == "--room") room = true;
    else if (a == "--room-iterations") room_iterations = std::stoi(next());
    else if (a == "--room-frames") room_frames = std::stoi(next());
    else if (a == "--room-dir") room_dir = next();
    else {
      std::fprintf(stderr, "bench_optimizer: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  nlohmann::json out;
  out["threads"] = core::ThreadCount();
  // Count sweep at 320x240, then the resolution sweep at the middle count (smallest first, so the
  // process peak after each entry is that entry's peak).
  const auto count_list = Split(counts);
  for (const auto& c : count_list) {
    out["by_count"].push_back(TimeConfig(std::stoll(c), 320, 240, iterations));
    if (!json) std::printf("%s\n", out["by_count"].back().dump().c_str());
  }
  const std::int64_t mid = std::stoll(count_list[count_list.size() / 2]);
  for (const auto& s : Split(sizes)) {
    int w = 0, h = 0;
    std::sscanf(s.c_str(), "%dx%d", &w, &h);
    out["by_resolution"].push_back(TimeConfig(mid, w, h, iterations));
    if (!json) std::printf("%s\n", out["by_resolution"].back().dump().c_str());
  }
  if (room) {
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
      out["room"].push_back(RoomFit(room_dir, *dataset, room_iterations, planes));
      if (!json) std::printf("%s\n", out["room"].back().dump().c_str());
    }
  }
  out["peak_memory_bytes"] = core::PeakMemoryBytes();
  if (json) std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
