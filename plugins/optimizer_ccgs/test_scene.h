// A small synthetic scene for the optimiser's tests and benchmark: textured planes (floor, back
// wall, side wall) made of known Gaussians, rendered by the rasteriser itself from a few cameras,
// with ground-truth masks and a segmented point cloud sampled from the same planes.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "ccgs/sdk/gaussian_optimizer.h"
#include "ccgs/sdk/types.h"
#include "framework/render/rasterizer.h"
#include "framework/render/sh_impl.h"

namespace ccgs::optim::testing {

struct TestScene {
  sdk::GaussianField truth;  // the Gaussians the views were rendered from (labels 1, 2, 3)
  std::vector<sdk::Frame> frames;
  std::vector<sdk::MaskSet> masks;
  sdk::SegmentedPointCloud cloud;
};

// `spacing` sets the ground-truth Gaussian density (smaller = more Gaussians), `views` the number of
// cameras, `noise` the std-dev of the point cloud's position noise (scene units). The views are
// rendered on `device` (CUDA makes large benchmark scenes quick to build).
inline TestScene MakeTestScene(int width, int height, int views, float spacing = 0.05f, float noise = 0.01f,
                               unsigned seed = 7, core::Device device = {}) {
  TestScene scene;
  sdk::GaussianField& g = scene.truth;
  g.sh_degree = 0;
  g.identity_dim = 3;
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.f, 1.f);
  auto add = [&](float x, float y, float z, int axis, sdk::label_t label, float r, float gc, float b) {
    g.means.insert(g.means.end(), {x, y, z});
    const float big = std::log(spacing * 0.8f), thin = std::log(spacing * 0.08f);
    for (int a = 0; a < 3; ++a) g.log_scales.push_back(a == axis ? thin : big);
    g.rotations.insert(g.rotations.end(), {1, 0, 0, 0});
    g.opacity_logits.push_back(3.f);
    for (float c : {r, gc, b}) g.sh.push_back(static_cast<float>((c - 0.5) / render::kShC0));
    for (int k = 1; k <= 3; ++k) g.identity.push_back(k == label ? 1.f : 0.f);
    g.labels.push_back(label);
  };
  auto checker = [](float u, float v) { return (static_cast<int>(std::floor(u * 4)) + static_cast<int>(std::floor(v * 4))) & 1; };
  // Floor y = 1 (OpenCV: y down), x in [-1.5, 1.5], z in [1, 4].
  for (float x = -1.5f; x <= 1.5f; x += spacing)
    for (float z = 1.f; z <= 4.f; z += spacing) {
      const float t = checker(x, z) ? 0.8f : 0.3f;
      add(x, 1.f, z, 1, 1, t, 0.4f + 0.2f * t, 0.2f);
    }
  // Back wall z = 4, x in [-1.5, 1.5], y in [-1, 1].
  for (float x = -1.5f; x <= 1.5f; x += spacing)
    for (float y = -1.f; y <= 1.f; y += spacing) {
      const float t = 0.5f + 0.4f * std::sin(3 * x) * std::cos(2 * y);
      add(x, y, 4.f, 2, 2, 0.2f, 0.3f + 0.3f * t, 0.4f + 0.5f * t);
    }
  // Side wall x = -1.5, y in [-1, 1], z in [1, 4].
  for (float z = 1.f; z <= 4.f; z += spacing)
    for (float y = -1.f; y <= 1.f; y += spacing) {
      const float t = checker(z, y) ? 0.9f : 0.5f;
      add(-1.5f, y, z, 0, 3, t, 0.25f, 0.3f * t);
    }
  // Cameras near the origin looking down +z, yawing a little.
  render::GaussianParams truth = render::ViewOf(g, 0);
  // The truth's buffers on the rendering device.
  render::DeviceArray<float> means(device), log_scales(device), quats(device), opacity(device), sh(device),
      identity(device);
  means.CopyFromHost(g.means);
  log_scales.CopyFromHost(g.log_scales);
  quats.CopyFromHost(g.rotations);
  opacity.CopyFromHost(g.opacity_logits);
  sh.CopyFromHost(g.sh);
  identity.CopyFromHost(g.identity);
  truth.means = means.data();
  truth.log_scales = log_scales.data();
  truth.quats = quats.data();
  truth.opacity_logits = opacity.data();
  truth.sh = sh.data();
  truth.features = identity.data();
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  render::DeviceArray<float> color_out(device), feat_out(device), alpha_out(device), depth_out(device);
  color_out.Resize(pixels * 3);
  feat_out.Resize(pixels * 3);
  alpha_out.Resize(pixels);
  depth_out.Resize(pixels);
  render::ForwardState state;
  for (int v = 0; v < views; ++v) {
    const double yaw = -0.25 + 0.5 * v / std::max(1, views - 1);
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    sdk::Frame frame;
    frame.index = v;
    frame.name = "view" + std::to_string(v);
    sdk::Camera& cam = frame.camera;
    cam.width = width;
    cam.height = height;
    cam.fx = cam.fy = 0.6 * width;
    cam.cx = (width - 1) / 2.0;
    cam.cy = (height - 1) / 2.0;
    cam.cam_to_world = {cy, 0, sy, 0.3 * std::sin(v * 1.3), 0, 1, 0, -0.1 * (v % 3), -sy, 0, cy, -0.5 + 0.1 * (v % 4),
                        0, 0, 0, 1};
    const auto rcam = render::RenderCamera::FromSdk(cam);
    render::RenderOutputs out;
    out.color = color_out.data();
    out.features = feat_out.data();
    out.alpha = alpha_out.data();
    out.depth = depth_out.data();
    render::Forward(device, rcam, truth, render::RenderOptions{}, out, &state);
    const std::vector<float> color = color_out.ToHost(), feat = feat_out.ToHost(), alpha = alpha_out.ToHost(),
                             depth = depth_out.ToHost();
    frame.rgb = sdk::ImageRgb8(width, height, 3);
    for (std::size_t p = 0; p < color.size(); ++p) {
      frame.rgb.pixels[p] = static_cast<std::uint8_t>(std::lround(std::clamp(color[p], 0.f, 1.f) * 255.f));
    }
    frame.depth = sdk::DepthImage(width, height, 1, 0.f);
    for (std::size_t p = 0; p < alpha.size(); ++p) frame.depth.pixels[p] = alpha[p] > 0.5f ? depth[p] / alpha[p] : 0.f;
    frame.depth_camera = frame.camera;
    sdk::MaskSet masks;
    masks.frame = v;
    masks.labels = sdk::LabelImage(width, height, 1, sdk::kNoObject);
    for (std::size_t p = 0; p < alpha.size(); ++p) {
      if (alpha[p] < 0.5f) continue;
      int best = 0;
      for (int k = 1; k < 3; ++k) best = feat[p * 3 + k] > feat[p * 3 + best] ? k : best;
      masks.labels.pixels[p] = best + 1;
    }
    scene.frames.push_back(std::move(frame));
    scene.masks.push_back(std::move(masks));
  }
  // P^s: every other ground-truth centre, jittered, with its colour and label.
  for (std::size_t i = 0; i < g.size(); i += 2) {
    for (int c = 0; c < 3; ++c) scene.cloud.xyz.push_back(g.means[i * 3 + c] + noise * normal(rng));
    for (int c = 0; c < 3; ++c) {
      const float col = std::clamp(0.5f + static_cast<float>(render::kShC0) * g.sh[i * 3 + c], 0.f, 1.f);
      scene.cloud.rgb.push_back(static_cast<std::uint8_t>(std::lround(col * 255)));
    }
    scene.cloud.labels.push_back(g.labels[i]);
  }
  return scene;
}

// The optimiser's input over a test scene (which must outlive it).
inline sdk::OptimizationInput InputOf(const TestScene& scene) {
  sdk::OptimizationInput input;
  input.frames = scene.frames;
  input.masks = scene.masks;
  input.cloud = &scene.cloud;
  return input;
}

}  // namespace ccgs::optim::testing
