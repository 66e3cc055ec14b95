// bench_render: time per forward + backward iteration of the rasteriser for Gaussian counts x
// resolutions on a given number of threads, with peak memory. Scenes are random Gaussians spread
// through the view frustum (depth 1..6) whose screen footprints shrink as the count grows, as in
// trained scenes (about four Gaussians per pixel within one sigma at 640x480). Colour uses SH
// degree 3, and the 16-d identity features, depth and alpha are rendered and differentiated too.
// With --field and --cameras, the same forward + backward is timed on a user's field (a 3DGS PLY,
// with or without identity columns: framework/scene/field_ply.h) from each of its cameras (a JSON
// camera list: framework/scene/camera_list.h), at the field's own SH degree and identity size, so
// the figures can be set beside any other rasteriser's on the same Gaussians and views.
//
//   bench_render [--json] [--threads 2] [--iterations 3] [--counts 10000,100000,300000]
//                [--resolutions 160x120,320x240,640x480] [--features 16] [--sh-degree 3]
//                [--device cpu|cuda]
//   bench_render --field FIELD.ply --cameras CAMERAS.json [--json] [--threads N] [--iterations N]
//                [--device cpu|cuda]
#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "framework/core/check.h"
#include "framework/core/command_line.h"
#include "framework/core/device.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/render/random_scene.h"
#include "framework/render/rasterizer.h"
#include "framework/scene/camera_list.h"
#include "framework/scene/field_ply.h"

using namespace ccgs;
using namespace ccgs::render;

namespace {

struct Args : core::BenchmarkFlags {
  Args() { threads = 2; }
  int iterations = 3;
  std::vector<long> counts = {10000, 100000, 300000};
  std::vector<std::pair<int, int>> resolutions = {{160, 120}, {320, 240}, {640, 480}};
  int features = 16;
  int sh_degree = 3;
};

constexpr const char* kUsage =
    "usage: bench_render [--json] [--threads N] [--iterations N] [--counts a,b,..] [--resolutions WxH,..]"
    " [--features D] [--sh-degree 0..3] [--device cpu|cuda]\n"
    "       bench_render --field FIELD.ply --cameras CAMERAS.json [--json] [--threads N] [--iterations N]"
    " [--device cpu|cuda]\n";

// Reads the command line into *a (the shared flags, then this benchmark's own); false when the
// usage was asked for. Throws core::UsageError for a bad command line.
bool Parse(int argc, char** argv, Args* a) {
  return a->Parse(argc, argv, [a](core::CommandLine& line) {
    if (line.Is("--iterations")) {
      a->iterations = static_cast<int>(line.Integer(1, 1000000));
    } else if (line.Is("--counts")) {
      a->counts.clear();
      for (const long long c : line.IntegerList(1)) a->counts.push_back(static_cast<long>(c));
    } else if (line.Is("--resolutions")) {
      a->resolutions.clear();
      for (const core::ImageSize& r : line.SizeList()) a->resolutions.push_back({r.width, r.height});
    } else if (line.Is("--features")) {
      a->features = static_cast<int>(line.Integer(0, kMaxFeatureDim));
    } else if (line.Is("--sh-degree")) {
      a->sh_degree = static_cast<int>(line.Integer(0, 3));
    } else {
      line.Unknown();
    }
  });
}

RenderCamera CameraAt(int width, int height) {
  sdk::Camera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = 0.9 * width;  // about 58 degrees horizontal field of view
  cam.cx = 0.5 * (width - 1);
  cam.cy = 0.5 * (height - 1);
  return RenderCamera::FromSdk(cam);
}

// A device copy of a host vector (or the host vector itself on the CPU).
struct DeviceCopy {
  DeviceArray<float> array;
  DeviceCopy(core::Device device, const std::vector<float>& host) : array(device) { array.CopyFromHost(host); }
  DeviceCopy(core::Device device, const float* host, std::size_t size) : array(device) {
    array.CopyFromHost(host, size);
  }
  float* data() { return array.data(); }
};

// The Gaussians of a host view copied to the device, with their gradient buffers.
struct DeviceGaussians {
  DeviceCopy means, log_scales, quats, opacity, sh, features;
  DeviceArray<float> v_means, v_log_scales, v_quats, v_opacity, v_sh, v_features, v_means2d;
  GaussianParams params;

  DeviceGaussians(core::Device device, const GaussianParams& host)
      : means(device, host.means, host.count * 3),
        log_scales(device, host.log_scales, host.count * 3),
        quats(device, host.quats, host.count * 4),
        opacity(device, host.opacity_logits, host.count),
        sh(device, host.sh, host.count * host.sh_coefficients * 3),
        features(device, host.features, host.features ? host.count * host.feature_dim : 0),
        v_means(device), v_log_scales(device), v_quats(device), v_opacity(device), v_sh(device), v_features(device),
        v_means2d(device), params(host) {
    params.means = means.data();
    params.log_scales = log_scales.data();
    params.quats = quats.data();
    params.opacity_logits = opacity.data();
    params.sh = sh.data();
    params.features = host.features ? features.data() : nullptr;
    const std::size_t n = static_cast<std::size_t>(host.count);
    v_means.Resize(n * 3);
    v_log_scales.Resize(n * 3);
    v_quats.Resize(n * 4);
    v_opacity.Resize(n);
    v_sh.Resize(n * host.sh_coefficients * 3);
    v_features.Resize(n * host.feature_dim);
    v_means2d.Resize(n * 2);
  }
  GaussianGradients Gradients() {
    return {v_means.data(), v_log_scales.data(), v_quats.data(), v_opacity.data(),
            v_sh.data(),    params.features ? v_features.data() : nullptr, v_means2d.data()};
  }
};

struct Result {
  long count = 0;
  int width = 0, height = 0;
  int view = -1;  // index in the camera list (--cameras), -1 for the generated views
  double forward_ms = 0, backward_ms = 0, total_ms = 0;
  double cpu_ms = 0;  // process CPU time per iteration (all threads): wall time on an idle machine x threads
  long long tile_entries = 0;  // Gaussian-tile pairs of the tile lists: the blend kernels' work
  double state_mb = 0, working_mb = 0, peak_rss_mb = 0;
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Median forward and backward times of `iterations` runs (after one warm-up) from one camera:
// colour, features (when the Gaussians have them), depth and alpha, all differentiated.
Result TimeView(core::Device device, DeviceGaussians& g, const RenderCamera& camera, int iterations) {
  const int w = camera.width, h = camera.height, features = g.params.features ? g.params.feature_dim : 0;
  const std::size_t px = static_cast<std::size_t>(w) * h;
  DeviceArray<float> color(device), feat(device), depth(device), alpha(device);
  color.Resize(px * 3);
  feat.Resize(px * features);
  depth.Resize(px);
  alpha.Resize(px);
  // Output gradients: a fixed pattern, like an L1 loss's signs.
  std::vector<float> host(px * std::max(3, features));
  for (std::size_t i = 0; i < host.size(); ++i) host[i] = (i * 2654435761u % 7) / 7.0f - 0.43f;
  DeviceCopy g_color(device, std::vector<float>(host.begin(), host.begin() + px * 3));
  DeviceCopy g_feat(device, std::vector<float>(host.begin(), host.begin() + px * features));
  DeviceCopy g_depth(device, std::vector<float>(host.begin(), host.begin() + px));
  DeviceCopy g_alpha(device, std::vector<float>(host.begin() + px, host.begin() + 2 * px));
  ForwardState state;
  const RenderOutputs outputs{color.data(), features > 0 ? feat.data() : nullptr, depth.data(), alpha.data()};
  const OutputGradients og{g_color.data(), features > 0 ? g_feat.data() : nullptr, g_depth.data(), g_alpha.data()};
  const GaussianGradients grads = g.Gradients();
  std::vector<double> fwd, bwd, cpu;
  for (int it = 0; it <= iterations; ++it) {  // iteration 0 warms up (allocations, caches)
    const std::clock_t c0 = std::clock();
    core::Timer t;
    Forward(device, camera, g.params, RenderOptions{}, outputs, &state);
    SynchronizeDevice(device);  // kernels are asynchronous: wait before reading the clock
    const double f = t.Milliseconds();
    t.Restart();
    Backward(g.params, state, og, grads);
    SynchronizeDevice(device);
    const double b = t.Milliseconds();
    if (it > 0) {
      fwd.push_back(f);
      bwd.push_back(b);
      cpu.push_back(1e3 * double(std::clock() - c0) / CLOCKS_PER_SEC);
    }
  }
  Result r;
  r.count = static_cast<long>(g.params.count);
  r.width = w;
  r.height = h;
  r.forward_ms = Median(fwd);
  r.backward_ms = Median(bwd);
  r.total_ms = r.forward_ms + r.backward_ms;
  r.cpu_ms = Median(cpu);
  r.tile_entries = state.intersection_count;
  r.state_mb = state.bytes() / 1048576.0;
  const double n = static_cast<double>(g.params.count);
  const double gaussian_floats = n * (3 + 3 + 4 + 1 + g.params.sh_coefficients * 3 + features) * 2 + n * 2.0;
  const double image_floats = double(px) * (3 + features + 2) * 2;
  r.working_mb = r.state_mb + (gaussian_floats + image_floats) * 4 / 1048576.0;
  r.peak_rss_mb = core::PeakMemoryBytes() / 1048576.0;
  return r;
}

void PrintLine(const Result& r) {
  std::printf("%7ld Gaussians %4dx%-4d", r.count, r.width, r.height);
  if (r.view >= 0) std::printf("  view %3d", r.view);
  std::printf("  forward %9.2f ms  backward %9.2f ms  total %9.2f ms  cpu %9.2f ms  tile entries %9lld  "
              "state %7.1f MB  peak RSS %7.1f MB\n",
              r.forward_ms, r.backward_ms, r.total_ms, r.cpu_ms, r.tile_entries, r.state_mb, r.peak_rss_mb);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  try {
    if (!Parse(argc, argv, &args)) {
      std::cout << kUsage;
      return 0;
    }
  } catch (const core::UsageError& e) {
    std::cerr << "bench_render: " << e.what() << "\n" << kUsage;
    return 2;
  }
  try {
    core::SetThreadCount(args.threads);
    const core::Device device = core::ResolveDevice(args.device);
    std::vector<Result> results;
    auto record = [&](Result r) {
      results.push_back(r);
      if (!args.json) PrintLine(r);
    };
    int sh_degree = args.sh_degree, features = args.features;
    std::string source = "random";
    if (!args.field.empty()) {
      const sdk::GaussianField field = scene::ReadFieldPly(args.field);
      const std::vector<sdk::Camera> cameras = scene::ReadCameraList(args.cameras);
      GaussianParams host = ViewOf(field);
      if (field.identity.empty()) {
        host.features = nullptr;
        host.feature_dim = 0;
      }
      sh_degree = host.sh_degree;
      features = host.features ? host.feature_dim : 0;
      source = args.field;
      for (std::size_t at = 0; (at = source.find_first_of("\"\\", at)) != std::string::npos; at += 2)
        source.insert(at, 1, '\\');  // a JSON string
      DeviceGaussians g(device, host);
      for (std::size_t v = 0; v < cameras.size(); ++v) {
        Result r = TimeView(device, g, RenderCamera::FromSdk(cameras[v]), args.iterations);
        r.view = static_cast<int>(v);
        record(r);
      }
    }
    for (const long n : args.field.empty() ? args.counts : std::vector<long>{}) {
      // One world-space scene per count, generated for the largest resolution.
      const auto [wmax, hmax] = *std::max_element(args.resolutions.begin(), args.resolutions.end());
      const double pixel_sigma = std::sqrt(double(wmax) * hmax * 4.0 / (double(std::max(1L, n)) * M_PI));
      const SceneBuffers<float> scene =
          RandomScene<float>(CameraAt(wmax, hmax), n, args.sh_degree, args.features, 1234, 1.0, 6.0, pixel_sigma);
      GaussianParams host = scene.View();
      if (args.features == 0) host.features = nullptr;
      DeviceGaussians g(device, host);
      for (const auto& [w, h] : args.resolutions) record(TimeView(device, g, CameraAt(w, h), args.iterations));
    }
    if (args.json) {
      std::printf("{\n  \"benchmark\": \"render\",\n  \"device\": \"%s\",\n  \"threads\": %d,\n  \"iterations\": %d,\n"
                  "  \"gaussians_from\": \"%s\",\n  \"sh_degree\": %d,\n  \"features\": %d,\n  \"peak_rss_mb\": %.1f,\n"
                  "  \"results\": [\n",
                  device.ToString().c_str(), args.threads, args.iterations, source.c_str(), sh_degree, features,
                  core::PeakMemoryBytes() / 1048576.0);
      for (std::size_t i = 0; i < results.size(); ++i) {
        const Result& r = results[i];
        std::printf("    {\"gaussians\": %ld, \"width\": %d, \"height\": %d, \"view\": %d, \"forward_ms\": %.3f, \"backward_ms\": %.3f, "
                    "\"iteration_ms\": %.3f, \"cpu_ms\": %.3f, \"tile_entries\": %lld, \"state_mb\": %.2f, \"working_mb\": %.2f, "
                    "\"peak_rss_mb\": %.1f}%s\n",
                    r.count, r.width, r.height, r.view, r.forward_ms, r.backward_ms, r.total_ms, r.cpu_ms, r.tile_entries, r.state_mb,
                    r.working_mb, r.peak_rss_mb, i + 1 < results.size() ? "," : "");
      }
      std::printf("  ]\n}\n");
    }
  } catch (const InputError& e) {
    std::cerr << "bench_render: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "bench_render: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
