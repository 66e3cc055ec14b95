// The associator_pointmap plugin: the CCGS pointmap association (accumulated-field mode by default,
// the paper's adjacent-frame mode selectable) behind the sdk::Associator interface.
#include "ccgs/sdk/plugin.h"
#include "plugins/association/associator_plugin.h"
#include "plugins/association/pointmap_association.h"

namespace ccgs::association {
namespace {
using PointmapAssociator = AssociatorPlugin<PointmapAssociation, PointmapAssociationOptions>;
}  // namespace
}  // namespace ccgs::association

CCGS_PLUGIN(ccgs::sdk::Associator, ccgs::association::PointmapAssociator, "org.ccgs.associator.pointmap", "1.0.0",
            "CCGS pointmap association: masks matched in 3D (nearest-point overlap, 1 - overlap/min cost, "
            "partial Hungarian) against the accumulated labelled field or the previous frame; builds P^s",
            ccgs::association::PointmapAssociationSchema)
