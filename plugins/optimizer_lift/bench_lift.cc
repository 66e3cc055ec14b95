// Lifting speed and memory: the closed-form vote of org.ccgs.optimizer.lift over V views of a
// field of N Gaussians (one forward pass and one blend-weight pass per view), then the segmented
// point cloud's 3D evidence (a P^s of --cloud-points labelled points near the field's surface).
//
//   bench_lift [--json] [--threads 2] [--device cpu] [--gaussians 1000000] [--views 200] [--size 640x480]
//              [--sh-degree 3] [--cloud-points 300000]
//   bench_lift --field FIELD.ply --cameras CAMERAS.json [--json] [--threads N] [--device cpu|cuda]
//
// The generated field fills the frustum of a reference camera (render/random_scene.h); the views
// look at its centre from a circle of eyes around the reference one. The id images split every
// view into 8 x 6 blocks, so a tile sees one to four ids, as with real masks. A user's field
// (any 3DGS PLY) is voted over the cameras of a camera list (scene/camera_list.h, which reads a
// 3DGS cameras.json too) with the same block ids.
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "framework/core/command_line.h"
#include "framework/core/device.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/render/device_array.h"
#include "framework/render/random_scene.h"
#include "framework/scene/camera_list.h"
#include "framework/scene/field_ply.h"
#include "plugins/optimizer_lift/field_vote.h"

using namespace ccgs;

namespace {

struct Args : core::BenchmarkFlags {
  Args() { threads = 2; }
  long gaussians = 1000000;
  int views = 200;
  int width = 640, height = 480;
  int sh_degree = 3;
  long cloud_points = 300000;  // 0: no P^s
};

constexpr const char* kUsage =
    "usage: bench_lift [--json] [--threads N] [--device cpu|cuda] [--gaussians N] [--views V] [--size WxH] "
    "[--sh-degree 0..3] [--cloud-points N]\n"
    "       bench_lift --field FIELD.ply --cameras CAMERAS.json [--json] [--threads N] [--device cpu|cuda]\n";

// Reads the command line into *a (the shared flags, then this benchmark's own); false when the
// usage was asked for. Throws core::UsageError for a bad command line.
bool Parse(int argc, char** argv, Args* a) {
  return a->Parse(argc, argv, [a](core::CommandLine& line) {
    if (line.Is("--gaussians")) {
      a->gaussians = static_cast<long>(line.Integer(1));
    } else if (line.Is("--views")) {
      a->views = static_cast<int>(line.Integer(1, 100000));
    } else if (line.Is("--size")) {
      const core::ImageSize size = line.Size();
      a->width = size.width;
      a->height = size.height;
    } else if (line.Is("--sh-degree")) {
      a->sh_degree = static_cast<int>(line.Integer(0, 3));
    } else if (line.Is("--cloud-points")) {
      a->cloud_points = static_cast<long>(line.Integer(0));
    } else {
      line.Unknown();
    }
  });
}

sdk::GaussianField GeneratedField(const Args& a, std::vector<sdk::Camera>* cameras) {
  const double origin[3] = {0, 0, 0}, centre[3] = {0, 0, 3.5};
  const sdk::Camera reference = render::LookAtCamera(a.width, a.height, 0.9 * a.width, origin, centre);
  const auto scene = render::RandomScene<float>(render::RenderCamera::FromSdk(reference), a.gaussians, a.sh_degree,
                                                0, 7, 1.0, 6.0, 2.0);
  sdk::GaussianField f = scene.ToField();
  for (int v = 0; v < a.views; ++v) {
    const double t = 2 * M_PI * v / a.views;
    const double eye[3] = {0.4 * std::cos(t), 0.3 * std::sin(t), 0.2 * std::sin(2 * t)};
    cameras->push_back(render::LookAtCamera(a.width, a.height, 0.9 * a.width, eye, centre));
  }
  return f;
}

sdk::LabelImage BlockIds(int width, int height, int view) {
  sdk::LabelImage ids(width, height, 1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) ids.at(x, y)[0] = 1 + x * 8 / width + 8 * (y * 6 / height);
  return ids;
}

// User + system CPU time of the process so far: on a shared machine, wall time alone overstates the work.
double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec + 1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

std::size_t FieldBytes(const sdk::GaussianField& f) {
  return (f.means.size() + f.log_scales.size() + f.rotations.size() + f.opacity_logits.size() + f.sh.size() +
          f.identity.size()) * sizeof(float) + f.labels.size() * sizeof(sdk::label_t);
}

nlohmann::json ForwardSplit(const lift::VoteSummary& s) {
  nlohmann::json split = nlohmann::json::object();
  for (const auto& [step, seconds] : s.forward_split) split[step] = seconds;
  return split;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  try {
    if (!Parse(argc, argv, &a)) {
      std::cout << kUsage;
      return 0;
    }
  } catch (const core::UsageError& e) {
    std::cerr << "bench_lift: " << e.what() << "\n" << kUsage;
    return 2;
  }
  core::SetThreadCount(a.threads);
  std::vector<sdk::Camera> cameras;
  sdk::GaussianField field;
  try {
    if (a.field.empty()) {
      field = GeneratedField(a, &cameras);
    } else {
      field = scene::ReadFieldPly(a.field);
      cameras = scene::ReadCameraList(a.cameras);
    }
  } catch (const std::exception& e) {
    std::cerr << "bench_lift: " << e.what() << "\n";
    return 1;
  }
  const std::size_t field_bytes = FieldBytes(field);
  std::vector<sdk::LabelImage> ids;
  for (std::size_t v = 0; v < cameras.size(); ++v)
    ids.push_back(BlockIds(cameras[v].width, cameras[v].height, static_cast<int>(v)));
  // P^s: every k-th Gaussian centre moved by a small deterministic offset, with ids of 48 slabs.
  sdk::SegmentedPointCloud cloud;
  const std::size_t stride =
      a.cloud_points > 0 ? std::max<std::size_t>(1, field.size() / static_cast<std::size_t>(a.cloud_points)) : 0;
  for (std::size_t i = 0; stride > 0 && i < field.size(); i += stride) {
    const float offset = 1e-3f * static_cast<float>(static_cast<int>(i % 7) - 3);
    for (int c = 0; c < 3; ++c) cloud.xyz.push_back(field.means[i * 3 + c] + offset);
    cloud.labels.push_back(static_cast<sdk::label_t>(1 + (i / stride) % 48));
  }
  const std::int64_t peak_before = core::PeakMemoryBytes();
  const double cpu_before = CpuSeconds();
  lift::VoteOptions options;
  options.device = a.device;
  core::Timer timer;
  sdk::GaussianField out;
  lift::VoteSummary s;
  double cloud_seconds = 0;
  try {
    lift::FieldVote vote(field, options);
    for (std::size_t v = 0; v < cameras.size(); ++v) vote.AddView(cameras[v], ids[v]);
    core::Timer cloud_timer;
    if (!cloud.labels.empty()) vote.AddPointCloud(cloud);
    cloud_seconds = cloud_timer.Seconds();
    out = field;
    s = vote.Finish(&out);
  } catch (const std::exception& e) {
    std::cerr << "bench_lift: " << e.what() << "\n";
    return 1;
  }
  const double seconds = timer.Seconds();
  const nlohmann::json result = {
      {"gaussians", static_cast<std::int64_t>(field.size())},
      {"views", s.views},
      {"width", cameras.empty() ? 0 : cameras[0].width},
      {"height", cameras.empty() ? 0 : cameras[0].height},
      {"sh_degree", field.sh_degree},
      {"threads", a.threads},
      {"device", s.device},
      {"gpu", core::CudaDeviceName(0)},
      {"gpu_peak_bytes", render::CudaPeakBytes()},
      {"seconds", seconds},
      {"seconds_per_view", s.views > 0 ? seconds / s.views : 0},
      {"forward_seconds", s.forward_seconds},
      {"forward_seconds_by_step", ForwardSplit(s)},
      {"weight_seconds", s.weight_seconds},
      {"merge_seconds", s.merge_seconds},
      {"cloud_points", s.cloud_points},
      {"cloud_seconds", cloud_seconds},
      {"cloud_supported", s.cloud_supported},
      {"tile_entries_per_view", s.views > 0 ? double(s.tile_entries) / s.views : 0},
      {"cpu_seconds", CpuSeconds() - cpu_before},
      {"seen", s.seen},
      {"labelled", s.labelled},
      {"ambiguous", s.ambiguous},
      {"field_bytes", field_bytes},
      {"vote_bytes", s.vote_bytes},
      {"vote_bytes_per_field_byte", double(s.vote_bytes) / double(field_bytes)},
      {"peak_memory_bytes_before_vote", peak_before},
      {"peak_memory_bytes", core::PeakMemoryBytes()}};
  if (a.json) {
    std::cout << result.dump(2) << "\n";
  } else {
    std::printf("forward passes by step:");
    for (const auto& [step, seconds] : s.forward_split) std::printf(" %s %.2f s", step.c_str(), seconds);
    std::printf("\n");
    std::printf("lift vote on %s: %lld Gaussians (SH %d), %d views at %dx%d, %d threads: %.2f s (%.3f s/view); %lld seen, "
                "%lld labelled (forward %.2f s, weights %.2f s, merge %.2f s, P^s of %lld points %.2f s; %.0f CPU s); vote state %.0f MiB = %.2f x the field's %.0f MiB; peak %.0f MiB (%.0f before)\n",
                s.device.c_str(), static_cast<long long>(field.size()), field.sh_degree, s.views, result["width"].get<int>(),
                result["height"].get<int>(), a.threads, seconds, result["seconds_per_view"].get<double>(),
                static_cast<long long>(s.seen), static_cast<long long>(s.labelled), s.forward_seconds, s.weight_seconds,
                s.merge_seconds, static_cast<long long>(s.cloud_points), cloud_seconds, CpuSeconds() - cpu_before, s.vote_bytes / 1048576.0,
                double(s.vote_bytes) / double(field_bytes), field_bytes / 1048576.0,
                core::PeakMemoryBytes() / 1048576.0, peak_before / 1048576.0);
  }
  return 0;
}
