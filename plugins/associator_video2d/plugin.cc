// The associator_video2d plugin: the 2D baseline (Hungarian on mask IoU between consecutive frames).
#include "ccgs/sdk/plugin.h"
#include "plugins/association/associator_plugin.h"
#include "plugins/association/video2d_association.h"

namespace ccgs::association {
namespace {

using Video2dAssociator = AssociatorPlugin<Video2dAssociation, Video2dAssociationOptions>;

}  // namespace
}  // namespace ccgs::association

CCGS_PLUGIN(ccgs::sdk::Associator, ccgs::association::Video2dAssociator, "org.ccgs.associator.video2d", "1.0.0",
            "2D baseline: consecutive frames' masks matched by a partial Hungarian assignment on mask IoU, no 3D",
            ccgs::association::Video2dAssociationSchema)
