// The associator_video2d plugin: the 2D baseline (Hungarian on mask IoU between consecutive frames).
#include "ccgs/sdk/plugin.h"
#include "plugins/association_common/associator_plugin.h"
#include "plugins/association_common/video2d_association.h"

namespace ccgs::association {
namespace {

Video2dAssociationOptions ReadOptions(sdk::PluginOptions& o) {
  Video2dAssociationOptions opt;
  opt.max_cost = o.GetDouble("max_cost", opt.max_cost);
  opt.Check();
  return opt;
}

using Video2dAssociator = AssociatorPlugin<Video2dAssociation, &ReadOptions>;

}  // namespace
}  // namespace ccgs::association

CCGS_PLUGIN(ccgs::sdk::Associator, ccgs::association::Video2dAssociator, "org.ccgs.associator.video2d", "1.0.0",
            "2D baseline: consecutive frames' masks matched by a partial Hungarian assignment on mask IoU, no 3D",
            "max_cost=0.7: pairs with 1 - IoU above this stay unmatched (new id)")
