// The associator_video2d plugin: the 2D baseline (Hungarian on mask IoU between consecutive frames).
#include "ccgs/sdk/plugin.h"
#include "plugins/association_common/video2d_association.h"

namespace ccgs::association {
namespace {

Video2dAssociationOptions ReadOptions(sdk::PluginOptions& o) {
  Video2dAssociationOptions opt;
  opt.max_cost = o.GetDouble("max_cost", opt.max_cost);
  opt.Check();
  return opt;
}

class Video2dAssociator : public sdk::Associator {
 public:
  explicit Video2dAssociator(sdk::PluginOptions& options) : association_(ReadOptions(options)) {}
  sdk::Status Associate(const sdk::AssociationInput& input, const sdk::ProgressCallback& progress,
                        sdk::AssociationResult* out) override {
    return sdk::Guard([&] {
      association_.Run(input, progress, out);
      return sdk::Status::Ok();
    });
  }

 private:
  Video2dAssociation association_;
};

}  // namespace
}  // namespace ccgs::association

CCGS_PLUGIN(ccgs::sdk::Associator, ccgs::association::Video2dAssociator, "org.ccgs.associator.video2d", "1.0.0",
            "2D baseline: consecutive frames' masks matched by a partial Hungarian assignment on mask IoU, no 3D",
            "max_cost=0.7: pairs with 1 - IoU above this stay unmatched (new id)")
