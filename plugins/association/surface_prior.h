// Planar prior of the merging pass: two ids whose voxels lie on one plane and touch are most likely
// two pieces of one wall, floor or ceiling (seen from different places, so no earlier frame's
// voxels joined them). Such a pair needs less evidence to merge (one frame where a mask covers
// both, still in at least merge_fraction of the frames that see both): a ceiling seen only at the
// edge of a few frames never collects the frames the general rule asks for. Flat objects on a
// wall (a poster) or the floor (a rug) are coplanar and touch too; masks keep them apart in most
// frames that see both, which the merge fraction still requires.
#pragma once

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "ccgs/sdk/types.h"
#include "plugins/association/label_field.h"

namespace ccgs::association {

class SurfacePrior {
 public:
  // Fits planes to the finished field's voxels of `ids` (resolved labels) only.
  SurfacePrior(const LabelField& field, const LabelUnion& merges, const std::vector<sdk::label_t>& ids);
  // Both ids are flat (at least kMinVoxels voxel centres, 90% of them within half a voxel of one
  // plane), their planes agree (normals within 10 degrees, each one's centre within a voxel of the
  // other's plane) and a voxel of one touches a voxel of the other.
  bool CoplanarNeighbours(sdk::label_t a, sdk::label_t b) const;

  static constexpr int kMinVoxels = 8;

 private:
  struct Surface {
    bool flat = false;
    double normal[3] = {0, 0, 0};
    double centre[3] = {0, 0, 0};
    std::vector<std::array<std::int64_t, 3>> cells;  // integer voxel coordinates
  };
  float voxel_;
  std::unordered_map<sdk::label_t, Surface> surfaces_;
};

}  // namespace ccgs::association
