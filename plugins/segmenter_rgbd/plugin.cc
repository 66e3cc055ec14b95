// The segmenter_rgbd plugin: weight-free graph-based RGB-D segmentation; see rgbd_segmentation.h.
#include "ccgs/sdk/plugin.h"
#include "plugins/common/mask_set.h"
#include "plugins/segmenter_rgbd/rgbd_segmentation.h"

namespace ccgs::segmenter_rgbd {
namespace {

class RgbdSegmenter : public sdk::Segmenter {
 public:
  explicit RgbdSegmenter(const RgbdSegmentationOptions& options) : options_(options) {}
  sdk::Status Segment(const sdk::Frame& frame, sdk::MaskSet* out) override {
    return sdk::Guard([&] {
      *out = plugins::MakeMaskSet(frame.index, SegmentRgbd(frame, options_));
      return sdk::Status::Ok();
    });
  }

 private:
  RgbdSegmentationOptions options_;
};

}  // namespace
}  // namespace ccgs::segmenter_rgbd

CCGS_PLUGIN(ccgs::sdk::Segmenter, ccgs::segmenter_rgbd::RgbdSegmenter, "org.ccgs.segmenter.rgbd", "1.0.0",
            "Weight-free RGB-D segmentation: graph-based regions over colour, depth and normal "
            "discontinuities, small regions merged",
            ccgs::segmenter_rgbd::RgbdSegmentationSchema)
