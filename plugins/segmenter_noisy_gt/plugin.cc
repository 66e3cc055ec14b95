// The segmenter_noisy_gt plugin, a benchmark tool named as such: it reads ground-truth instance
// images and hands out SAM-like inconsistent masks (random per-frame ids, splits, merges, part
// masks, boundary jitter, drops), so association can be measured under realistic segmenter noise.
//
// Ground truth for a frame named N is the first file that exists of
//   <gt_dir>/N.png, and for Replica-style names rgb_<i>: <gt_dir>/semantic_instance_<i>.png
// (a dataset folder itself may be given: its semantic_instance/ subfolder is used).
#include <filesystem>
#include <stdexcept>

#include "ccgs/sdk/plugin.h"
#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/image_io.h"
#include "plugins/common/mask_set.h"
#include "plugins/segmenter_noisy_gt/noisy_masks.h"

namespace ccgs::segmenter_noisy_gt {
namespace {

namespace fs = std::filesystem;

struct NoisyGtOptions : MaskNoiseOptions {
  fs::path gt_dir;
};

const sdk::OptionSchema<NoisyGtOptions>& NoisyGtSchema() {
  static const sdk::OptionSchema<NoisyGtOptions> schema{
      MaskNoiseSchema(),
      {sdk::Text("gt_dir", &NoisyGtOptions::gt_dir,
                 "folder of ground-truth id PNGs (<frame>.png or semantic_instance_<i>.png), or a dataset folder "
                 "with semantic_instance/")
           .Required()}};
  return schema;
}

class NoisyGtSegmenter : public sdk::Segmenter {
 public:
  explicit NoisyGtSegmenter(const NoisyGtOptions& options) : gt_dir_(options.gt_dir), noise_(options) {
    if (fs::is_directory(gt_dir_ / "semantic_instance")) gt_dir_ /= "semantic_instance";
    if (!fs::is_directory(gt_dir_)) throw std::invalid_argument("option 'gt_dir': '" + gt_dir_.string() + "' is not a folder");
  }

  sdk::Status Segment(const sdk::Frame& frame, sdk::MaskSet* out) override {
    return sdk::Guard([&] {
      sdk::LabelImage gt = io::ReadLabelPng(GroundTruthFile(frame));
      const int w = frame.camera.width > 0 ? frame.camera.width : frame.rgb.width;
      const int h = frame.camera.height > 0 ? frame.camera.height : frame.rgb.height;
      if (gt.width != w || gt.height != h) {
        CCGS_WARN(plugins::DescribeFrame(frame) << ": ground truth is " << gt.width << "x" << gt.height << ", resized to "
                                       << w << "x" << h << " (nearest neighbour)");
        gt = io::ResizeLabels(gt, w, h);
      }
      *out = plugins::MakeMaskSet(frame.index, MakeNoisyMasks(gt, noise_, frame.index));
      return sdk::Status::Ok();
    });
  }

 private:
  fs::path GroundTruthFile(const sdk::Frame& frame) const {
    std::vector<fs::path> candidates = {gt_dir_ / (frame.name + ".png")};
    if (frame.name.rfind("rgb_", 0) == 0) candidates.push_back(gt_dir_ / ("semantic_instance_" + frame.name.substr(4) + ".png"));
    for (const auto& c : candidates) {
      if (fs::exists(c)) return c;
    }
    CCGS_CHECK_INPUT(false, plugins::DescribeFrame(frame) << ": no ground-truth instance image; looked for "
                                                 << candidates.front().string());
    return {};
  }

  fs::path gt_dir_;
  MaskNoiseOptions noise_;
};

}  // namespace
}  // namespace ccgs::segmenter_noisy_gt

CCGS_PLUGIN(ccgs::sdk::Segmenter, ccgs::segmenter_noisy_gt::NoisyGtSegmenter, "org.ccgs.segmenter.noisy_gt", "1.0.0",
            "Benchmark tool: SAM-like inconsistent masks made from ground-truth instance images",
            ccgs::segmenter_noisy_gt::NoisyGtSchema)
