// The pointmap_depth plugin: world points from depth, intrinsics and pose (confidence 0 where depth
// is missing; depth at its own resolution is sampled along each colour pixel's ray).
#include "ccgs/sdk/plugin.h"
#include "plugins/pointmap_depth/depth_pointmap.h"

namespace ccgs::pointmap_depth {
namespace {

class DepthPointmapProvider : public sdk::PointmapProvider {
 public:
  explicit DepthPointmapProvider(const DepthPointmapOptions& options) : options_(options) { options_.Check(); }
  sdk::Status Compute(std::span<const sdk::Frame> frames, const sdk::ProgressCallback& progress,
                      std::vector<sdk::Pointmap>* out) override {
    return sdk::Guard([&] {
      out->clear();
      out->reserve(frames.size());
      for (std::size_t i = 0; i < frames.size(); ++i) {
        out->push_back(DepthToPointmap(frames[i], options_));
        if (!sdk::ReportProgress(progress, {"pointmaps", static_cast<std::int64_t>(i + 1),
                                            static_cast<std::int64_t>(frames.size()), {}})) {
          break;
        }
      }
      return sdk::Status::Ok();
    });
  }

 private:
  DepthPointmapOptions options_;
};

}  // namespace
}  // namespace ccgs::pointmap_depth

CCGS_PLUGIN(ccgs::sdk::PointmapProvider, ccgs::pointmap_depth::DepthPointmapProvider, "org.ccgs.pointmap.depth",
            "1.0.0", "Back-projects depth with intrinsics and pose into world points (RGB-D datasets)",
            ccgs::pointmap_depth::DepthPointmapSchema)
