#include "plugins/pointmap_files/pointmap_files.h"

#include <cmath>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/limits.h"
#include "framework/io/npy.h"
#include "plugins/common/frame_samples.h"
#include "plugins/common/mask_set.h"

namespace ccgs::pointmap_files {

namespace fs = std::filesystem;

namespace {

fs::path FindFile(const PointmapFilesOptions& options, const sdk::Frame& frame, const std::string& suffix) {
  const fs::path by_name = options.dir / (frame.name + suffix + ".npy");
  if (!frame.name.empty() && fs::exists(by_name)) return by_name;
  const fs::path by_index = options.dir / (std::to_string(frame.index) + suffix + ".npy");
  if (fs::exists(by_index)) return by_index;
  return {};
}

}  // namespace

sdk::Pointmap ReadFramePointmap(const sdk::Frame& frame, const PointmapFilesOptions& options) {
  const fs::path points_path = FindFile(options, frame, "");
  CCGS_CHECK_INPUT(!points_path.empty(), plugins::DescribeFrame(frame) << ": no pointmap file; looked for "
                                                              << (options.dir / (frame.name + ".npy")).string()
                                                              << " and " << (options.dir / (std::to_string(frame.index) + ".npy")).string());
  const io::NpyArray points = io::ReadNpy(points_path);
  CCGS_CHECK_INPUT(points.shape.size() == 3 && points.shape[2] == 3 && points.shape[0] > 0 && points.shape[1] > 0,
                   points_path.string() << ": expected shape (H, W, 3), got " << points.shape.size() << " dimensions");
  CCGS_CHECK_INPUT(points.dtype == io::NpyDtype::kFloat32 || points.dtype == io::NpyDtype::kFloat64,
                   points_path.string() << ": expected float32 or float64 points, got " << io::NpyDescr(points.dtype));
  io::CheckImageSize(points_path, static_cast<std::uint64_t>(points.shape[1]), static_cast<std::uint64_t>(points.shape[0]));
  const int h = static_cast<int>(points.shape[0]), w = static_cast<int>(points.shape[1]);
  const std::vector<float> xyz = points.AsFloat();
  std::vector<float> conf(static_cast<std::size_t>(w) * h, 1.0f);
  const fs::path conf_path = FindFile(options, frame, "_conf");
  if (!conf_path.empty()) {
    const io::NpyArray c = io::ReadNpy(conf_path);
    CCGS_CHECK_INPUT(c.shape.size() == 2 && c.shape[0] == h && c.shape[1] == w,
                     conf_path.string() << ": expected shape (" << h << ", " << w << ") to match " << points_path.filename().string());
    conf = c.AsFloat();
  }
  auto [fw, fh] = plugins::FrameSize(frame);
  if (fw <= 0 || fh <= 0) fw = w, fh = h;
  if (fw != w || fh != h) {
    CCGS_WARN(points_path.string() << ": pointmap is " << w << "x" << h << ", resized to the frame's " << fw << "x" << fh
                                   << " (nearest neighbour)");
  }
  sdk::Pointmap pm;
  pm.frame = frame.index;
  pm.width = fw;
  pm.height = fh;
  pm.xyz.assign(static_cast<std::size_t>(fw) * fh * 3, 0.0f);
  pm.confidence.assign(static_cast<std::size_t>(fw) * fh, 0.0f);
  std::int64_t non_finite = 0;
  for (int y = 0; y < fh; ++y) {
    const int sy = std::min(h - 1, static_cast<int>((y + 0.5) * h / fh));
    for (int x = 0; x < fw; ++x) {
      const int sx = std::min(w - 1, static_cast<int>((x + 0.5) * w / fw));
      const std::size_t s = static_cast<std::size_t>(sy) * w + sx, d = static_cast<std::size_t>(y) * fw + x;
      const float* p = &xyz[s * 3];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        ++non_finite;
        continue;
      }
      std::copy_n(p, 3, &pm.xyz[d * 3]);
      const float c = conf[s];
      pm.confidence[d] = std::isfinite(c) && c > options.min_confidence ? c : 0.0f;
    }
  }
  if (non_finite > 0) {
    CCGS_WARN(points_path.string() << ": " << non_finite << " points are NaN or infinite; they get confidence 0");
  }
  return pm;
}

}  // namespace ccgs::pointmap_files
