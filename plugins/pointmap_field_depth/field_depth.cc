#include "plugins/pointmap_field_depth/field_depth.h"

#include <stdexcept>
#include <vector>

#include "framework/core/parallel_for.h"
#include "framework/render/rasterizer.h"

namespace ccgs::field_depth {

const sdk::OptionSchema<FieldDepthOptions>& FieldDepthSchema() {
  using O = FieldDepthOptions;
  static const sdk::OptionSchema<O> schema{
      sdk::Text("field", &O::field, "the 3DGS PLY whose depth is rendered (any 3DGS PLY)").Required(),
      sdk::Number("min_alpha", &O::min_alpha, sdk::Between(0, 1),
                  "pixels whose accumulated opacity is below this get no point")};
  return schema;
}

void FieldDepthOptions::Check() const {
  FieldDepthSchema().Check(*this);
  if (field.empty()) throw std::invalid_argument("option 'field' is empty");
}

sdk::Pointmap FieldPointmap(const sdk::GaussianField& field, const sdk::Camera& camera, double min_alpha) {
  const int w = camera.width, h = camera.height;
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  std::vector<float> depth(pixels), alpha(pixels);
  render::RenderOutputs outputs;
  outputs.depth = depth.data();
  outputs.alpha = alpha.data();
  // Depth and alpha do not depend on colour or identity: degree 0, no features.
  render::GaussianParams g = render::ViewOf(field, 0);
  g.features = nullptr;
  g.feature_dim = 0;
  render::ForwardState state;
  render::Forward(core::Device{}, render::RenderCamera::FromSdk(camera), g, render::RenderOptions{}, outputs, &state);
  sdk::Pointmap map;
  map.width = w;
  map.height = h;
  map.xyz.assign(pixels * 3, 0.f);
  map.confidence.assign(pixels, 0.f);
  const auto& m = camera.cam_to_world;
  const float floor_alpha = static_cast<float>(std::max(min_alpha, 1e-6));
  core::ParallelForRange(h, 16, [&](std::int64_t y0, std::int64_t y1) {
    for (std::int64_t y = y0; y < y1; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t p = static_cast<std::size_t>(y) * w + x;
        if (alpha[p] < floor_alpha) continue;
        const double z = depth[p] / alpha[p];
        if (!(z > 0)) continue;
        const double c[3] = {(x - camera.cx) / camera.fx * z, (y - camera.cy) / camera.fy * z, z};
        for (int r = 0; r < 3; ++r)
          map.xyz[p * 3 + r] = static_cast<float>(m[r * 4] * c[0] + m[r * 4 + 1] * c[1] + m[r * 4 + 2] * c[2] + m[r * 4 + 3]);
        map.confidence[p] = alpha[p];
      }
  });
  return map;
}

}  // namespace ccgs::field_depth
