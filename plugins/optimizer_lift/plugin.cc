// The optimizer plugin "org.ccgs.optimizer.lift": segments an existing 3DGS field by lifting the
// consistent masks onto it (closed-form blend-weight vote, with the segmented point cloud's labels
// weighed in), geometry and colour unchanged.
#include "ccgs/sdk/plugin.h"
#include "framework/scene/field_ply.h"
#include "plugins/optimizer_lift/lift.h"

namespace ccgs::lift {

class LiftOptimizer final : public sdk::GaussianOptimizer {
 public:
  explicit LiftOptimizer(const LiftOptions& options) : options_(options) {
    options_.Check();
    scene::CheckFieldPlyHeader(options_.field);  // a wrong file fails before any stage runs
  }

  sdk::Status Optimize(const sdk::OptimizationInput& input, const sdk::ProgressCallback& progress,
                       sdk::GaussianField* field, sdk::StageSummary* summary) override {
    return sdk::Guard([&] {
      RunLift(options_, input, progress, field, summary);
      return sdk::Status::Ok();
    });
  }

 private:
  LiftOptions options_;
};

}  // namespace ccgs::lift

CCGS_PLUGIN(ccgs::sdk::GaussianOptimizer, ccgs::lift::LiftOptimizer, "org.ccgs.optimizer.lift", "0.2.0",
            "Segments an existing 3DGS field (any 3DGS PLY): each Gaussian takes the consistent mask id that "
            "most of its blend weight lands on, weighed with the labels of its nearest P^s points; geometry and "
            "colour unchanged",
            ccgs::lift::LiftSchema)
