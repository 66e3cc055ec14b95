#include "plugins/pointmap_depth/depth_pointmap.h"

#include <cmath>
#include <stdexcept>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "plugins/common/mask_set.h"

namespace ccgs::pointmap_depth {

const sdk::OptionSchema<DepthPointmapOptions>& DepthPointmapSchema() {
  using O = DepthPointmapOptions;
  static const sdk::OptionSchema<O> schema{
      sdk::Number("min_depth", &O::min_depth, sdk::AtLeast(0), "metres; readings at or below are missing (confidence 0)"),
      sdk::Number("max_depth", &O::max_depth, sdk::AtLeast(0), "metres; readings beyond are missing; 0 = no limit")};
  return schema;
}

void DepthPointmapOptions::Check() const {
  DepthPointmapSchema().Check(*this);
  if (max_depth > 0 && max_depth <= min_depth) throw std::invalid_argument("option 'max_depth' must exceed 'min_depth'");
}

sdk::Pointmap DepthToPointmap(const sdk::Frame& frame, const DepthPointmapOptions& options) {
  const sdk::Camera& cam = frame.camera;
  const sdk::DepthImage& depth = frame.depth;
  CCGS_CHECK_INPUT(!depth.empty(), plugins::DescribeFrame(frame) << ": no depth image (pointmap_depth needs RGB-D frames)");
  CCGS_CHECK_INPUT(depth.channels == 1 && depth.pixels.size() == depth.pixel_count(),
                   plugins::DescribeFrame(frame) << ": depth must be a one-channel image");
  CCGS_CHECK_INPUT(cam.width > 0 && cam.height > 0 && cam.fx > 0 && cam.fy > 0,
                   plugins::DescribeFrame(frame) << ": camera has no usable intrinsics");
  for (double v : cam.cam_to_world) {
    CCGS_CHECK_INPUT(std::isfinite(v), plugins::DescribeFrame(frame) << ": camera pose is not finite");
  }
  // Depth intrinsics: the depth camera's when it matches the depth image, else the colour camera's
  // scaled to the depth resolution.
  sdk::Camera dc = frame.depth_camera;
  if (!(dc.width == depth.width && dc.height == depth.height && dc.fx > 0 && dc.fy > 0)) {
    const double sx = static_cast<double>(depth.width) / cam.width, sy = static_cast<double>(depth.height) / cam.height;
    dc.width = depth.width;
    dc.height = depth.height;
    dc.fx = cam.fx * sx;
    dc.fy = cam.fy * sy;
    dc.cx = (cam.cx + 0.5) * sx - 0.5;
    dc.cy = (cam.cy + 0.5) * sy - 0.5;
  }
  sdk::Pointmap pm;
  pm.frame = frame.index;
  pm.width = cam.width;
  pm.height = cam.height;
  const std::size_t n = static_cast<std::size_t>(cam.width) * cam.height;
  pm.xyz.assign(n * 3, 0.0f);
  pm.confidence.assign(n, 0.0f);
  const auto& m = cam.cam_to_world;
  const bool same_grid = dc.width == cam.width && dc.height == cam.height && dc.fx == cam.fx && dc.fy == cam.fy &&
                         dc.cx == cam.cx && dc.cy == cam.cy;
  core::ParallelFor(cam.height, [&](std::int64_t v) {
    const double yn = (static_cast<double>(v) - cam.cy) / cam.fy;
    for (int u = 0; u < cam.width; ++u) {
      const double xn = (u - cam.cx) / cam.fx;
      int du = u, dv = static_cast<int>(v);
      if (!same_grid) {
        du = static_cast<int>(std::lround(dc.fx * xn + dc.cx));
        dv = static_cast<int>(std::lround(dc.fy * yn + dc.cy));
        if (du < 0 || dv < 0 || du >= dc.width || dv >= dc.height) continue;
      }
      const float d = depth.pixels[static_cast<std::size_t>(dv) * depth.width + du];
      if (!std::isfinite(d) || d <= options.min_depth || (options.max_depth > 0 && d > options.max_depth)) continue;
      const double xc = xn * d, yc = yn * d, zc = d;
      const std::size_t p = static_cast<std::size_t>(v) * cam.width + u;
      pm.xyz[p * 3 + 0] = static_cast<float>(m[0] * xc + m[1] * yc + m[2] * zc + m[3]);
      pm.xyz[p * 3 + 1] = static_cast<float>(m[4] * xc + m[5] * yc + m[6] * zc + m[7]);
      pm.xyz[p * 3 + 2] = static_cast<float>(m[8] * xc + m[9] * yc + m[10] * zc + m[11]);
      pm.confidence[p] = 1.0f;
    }
  }, 8);
  return pm;
}

}  // namespace ccgs::pointmap_depth
