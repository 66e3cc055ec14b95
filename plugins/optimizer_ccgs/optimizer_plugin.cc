// The optimizer plugin "org.ccgs.optimizer.ccgs": the CCGS piecewise-plane constrained Gaussian
// segmentation field optimiser behind the SDK's GaussianOptimizer interface.
#include "ccgs/sdk/plugin.h"
#include "framework/core/device.h"
#include "plugins/optimizer_ccgs/memory_estimate.h"
#include "plugins/optimizer_ccgs/trainer.h"

namespace ccgs::optim {

class CcgsOptimizer final : public sdk::GaussianOptimizer {
 public:
  // The schema has checked each option; Check() adds the cross-field rule, and the device is
  // resolved here (its one check), so a GPU this machine lacks fails when the plugin is created,
  // before any stage runs.
  explicit CcgsOptimizer(const OptimizerOptions& options) : options_(options) {
    options_.Check();
    core::ResolveDevice(options_.device);
  }

  sdk::Status Optimize(const sdk::OptimizationInput& input, const sdk::ProgressCallback& progress,
                       sdk::GaussianField* field, sdk::StageSummary* summary) override {
    return sdk::Guard([&] {
      // Refused with the figures before anything is allocated when it cannot fit.
      const MemoryEstimate estimate =
          EstimateMemory(options_, InitialGaussianCount(options_, input), input.frames);
      if (const std::string problem = CheckMemory(estimate, AvailableMemoryBytes(), options_); !problem.empty()) {
        return sdk::Status::Error(problem);
      }
      RunOptimization(options_, input, progress, field, summary);
      return sdk::Status::Ok();
    });
  }

 private:
  OptimizerOptions options_;
};

}  // namespace ccgs::optim

CCGS_PLUGIN(ccgs::sdk::GaussianOptimizer, ccgs::optim::CcgsOptimizer, "org.ccgs.optimizer.ccgs", "0.1.0",
            "CCGS optimiser: 3DGS with identity encodings, L_2d/L_3d segmentation losses, piecewise-plane "
            "regularisation and plane-projected splits",
            ccgs::optim::OptimizerSchema)
