// The segmenter_rgbd plugin: weight-free graph-based RGB-D segmentation; see rgbd_segmentation.h.
#include "ccgs/sdk/plugin.h"
#include "plugins/association_common/mask_set.h"
#include "plugins/association_common/rgbd_segmentation.h"

namespace ccgs::association {
namespace {

class RgbdSegmenter : public sdk::Segmenter {
 public:
  explicit RgbdSegmenter(sdk::PluginOptions& o) {
    options_.k = o.GetDouble("k", options_.k);
    options_.colour_weight = o.GetDouble("colour_weight", options_.colour_weight);
    options_.depth_scale = o.GetDouble("depth_scale", options_.depth_scale);
    options_.normal_weight = o.GetDouble("normal_weight", options_.normal_weight);
    options_.min_region = o.GetDouble("min_region", options_.min_region);
    options_.blur = o.GetDouble("blur", options_.blur);
    options_.Check();
  }
  sdk::Status Segment(const sdk::Frame& frame, sdk::MaskSet* out) override {
    return sdk::Guard([&] {
      *out = MakeMaskSet(frame.index, SegmentRgbd(frame, options_));
      return sdk::Status::Ok();
    });
  }

 private:
  RgbdSegmentationOptions options_;
};

}  // namespace
}  // namespace ccgs::association

CCGS_PLUGIN(ccgs::sdk::Segmenter, ccgs::association::RgbdSegmenter, "org.ccgs.segmenter.rgbd", "1.0.0",
            "Weight-free RGB-D segmentation: graph-based regions over colour, depth and normal "
            "discontinuities, small regions merged",
            "k=20: region size scale at 320x240, scaled with the pixel count (larger = larger regions)\n"
            "colour_weight=1: weight of the RGB difference\n"
            "depth_scale=1: a depth jump of this fraction of the depth weighs 1\n"
            "normal_weight=2: weight of 1 - cos(normal angle)\n"
            "min_region=0.002: regions below this fraction of the image are merged into a neighbour\n"
            "blur=0.8: Gaussian sigma (pixels) on colour before segmenting")
