// Ray casting and closest-point queries against a synth::Scene (Open3D's RaycastingScene inside
// raycaster.cc, never in this header). Renders RGB, depth and instance ids for a camera, and
// answers "how far is this point from object k" for ground-truth checks.
#pragma once

#include <memory>
#include <vector>

#include "ccgs/sdk/types.h"
#include "framework/synth/scene.h"

namespace ccgs::synth {

struct RenderedView {
  sdk::ImageRgb8 rgb;       // shaded, textured
  sdk::DepthImage depth;    // metres along the optical axis, 0 = no hit
  sdk::LabelImage instance; // object id per pixel, kNoObject = no hit
};

// First hits of a batch of rays.
struct RayHits {
  std::vector<float> t;             // [N] hit distance in units of the ray direction's length; inf = miss
  std::vector<sdk::label_t> id;     // [N] object id, kNoObject = miss
  std::vector<float> normal;        // [N * 3] geometric normal of the hit triangle (not oriented)
};

class Raycaster {
 public:
  explicit Raycaster(const Scene& scene);  // the scene must outlive the raycaster
  ~Raycaster();
  Raycaster(const Raycaster&) = delete;
  Raycaster& operator=(const Raycaster&) = delete;

  // Renders one view; safe to call from several threads at once. `threads` = 0 lets the ray
  // caster use every core (use 1 when frames are already rendered in parallel).
  RenderedView Render(const sdk::Camera& camera, int threads = 0) const;

  // Casts rays given as [N * 6] (origin x y z, direction x y z).
  RayHits Cast(const std::vector<float>& rays, int threads = 0) const;

  // Distance from each point ([N * 3]) to the surface of the object with `id`.
  std::vector<float> DistanceToObject(sdk::label_t id, const std::vector<float>& points) const;
  // Distance from each point ([N * 3]) to the nearest surface of any object other than `id`.
  std::vector<float> DistanceToOthers(sdk::label_t id, const std::vector<float>& points) const;
  // Id of the object whose surface is closest to each point.
  std::vector<sdk::label_t> ClosestObject(const std::vector<float>& points) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ccgs::synth
