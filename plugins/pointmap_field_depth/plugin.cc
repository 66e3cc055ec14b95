// The pointmap plugin "org.ccgs.pointmap.field_depth": world points from the expected depth of an
// existing Gaussian field seen by each frame's camera (confidence: the accumulated opacity).
#include "ccgs/sdk/plugin.h"
#include "framework/core/check.h"
#include "framework/scene/field_ply.h"
#include "plugins/pointmap_field_depth/field_depth.h"

namespace ccgs::field_depth {
namespace {

class FieldDepthProvider : public sdk::PointmapProvider {
 public:
  explicit FieldDepthProvider(const FieldDepthOptions& options) : options_(options) {
    options_.Check();
    scene::CheckFieldPlyHeader(options_.field);  // a wrong file fails before any stage runs
  }
  sdk::Status Compute(std::span<const sdk::Frame> frames, const sdk::ProgressCallback& progress,
                      std::vector<sdk::Pointmap>* out) override {
    return sdk::Guard([&] {
      const sdk::GaussianField field = scene::ReadFieldPly(options_.field);
      CCGS_CHECK_INPUT(field.size() > 0, options_.field << ": the field has no Gaussians");
      out->clear();
      out->reserve(frames.size());
      std::int64_t valid = 0;
      for (std::size_t i = 0; i < frames.size(); ++i) {
        sdk::Pointmap map = FieldPointmap(field, frames[i].camera, options_.min_alpha);
        map.frame = frames[i].index;
        for (float c : map.confidence) valid += c > 0;
        out->push_back(std::move(map));
        if (!sdk::ReportProgress(progress, {"pointmaps", static_cast<std::int64_t>(i + 1),
                                            static_cast<std::int64_t>(frames.size()), {}})) {
          break;
        }
      }
      CCGS_CHECK_INPUT(valid > 0 || out->size() < frames.size(),
                       options_.field << ": no camera of the " << frames.size()
                                      << " frames sees the field (every rendered depth is empty): the field and the "
                                         "dataset's poses are not in the same frame");
      return sdk::Status::Ok();
    });
  }

 private:
  FieldDepthOptions options_;
};

}  // namespace
}  // namespace ccgs::field_depth

CCGS_PLUGIN(ccgs::sdk::PointmapProvider, ccgs::field_depth::FieldDepthProvider, "org.ccgs.pointmap.field_depth",
            "1.0.0",
            "Renders the expected depth of an existing 3DGS field from each camera and back-projects it into world "
            "points (confidence: accumulated opacity); needs no sensor depth",
            ccgs::field_depth::FieldDepthSchema)
