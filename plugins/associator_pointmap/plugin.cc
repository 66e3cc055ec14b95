// The associator_pointmap plugin: the CCGS pointmap association (accumulated-field mode by default,
// the paper's adjacent-frame mode selectable) behind the sdk::Associator interface.
#include "ccgs/sdk/plugin.h"
#include "plugins/association_common/associator_plugin.h"
#include "plugins/association_common/pointmap_association.h"

namespace ccgs::association {
namespace {
using PointmapAssociator = AssociatorPlugin<PointmapAssociation, &ReadPointmapAssociationOptions>;
}  // namespace
}  // namespace ccgs::association

CCGS_PLUGIN(ccgs::sdk::Associator, ccgs::association::PointmapAssociator, "org.ccgs.associator.pointmap", "1.0.0",
            "CCGS pointmap association: masks matched in 3D (nearest-point overlap, 1 - overlap/min cost, "
            "partial Hungarian) against the accumulated labelled field or the previous frame; builds P^s",
            "mode=accumulated: 'accumulated' (match against the voxelised field of all earlier frames) or "
            "'adjacent' (the paper: previous frame only)\n"
            "search=kdtree: adjacent mode nearest-partner search, 'kdtree' (exact) or 'voxel' (hash, approximate)\n"
            "voxel_size=0: voxel edge of the field and of P^s in world units; 0 = twice the median point spacing\n"
            "tau=0: adjacent mode farthest partner distance; 0 = twice the voxel size\n"
            "max_cost=0.5: pairs with cost 1 - overlap/min(|Ma|,|Mb|) above this stay unmatched (new id)\n"
            "sample_stride=0: match every n-th pixel in x and y; 0 = about 20000 samples per frame\n"
            "min_confidence=0: points with confidence <= this are ignored\n"
            "join_fraction=0.5: an unmatched mask with this share of its points on one object joins it (while "
            "merging, in the relabelling pass)\n"
            "split_share=0.01: least share of a mask an absorbed object must make up\n"
            "split_cover=0.5: a mask covering this fraction of an object's visible points absorbs it; a mask "
            "absorbing two objects is split between them\n"
            "min_absorbed=8: fewest samples of an object a mask must cover to absorb it\n"
            "merge_min_frames=3: ids one mask covers together in this many frames of the sequence (0 = never "
            "merge) ...\n"
            "merge_fraction=0.5: ... and in this fraction of the frames that see both become one id\n"
            "new_part_fraction=1: a matched mask with this fraction of its points on unknown space gives that "
            "part a provisional id (1 = off)\n"
            "refine=true: relabel every frame against the finished field")
