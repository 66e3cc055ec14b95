// The 2D baseline the CCGS method is measured against: consecutive frames' masks matched by a
// partial Hungarian assignment on plain 2D mask IoU (cost 1 - IoU), ids carried forward, no 3D.
#pragma once

#include "ccgs/sdk/associator.h"
#include "ccgs/sdk/options.h"

namespace ccgs::association {

struct Video2dAssociationOptions {
  double max_cost = 0.7;  // pairs with 1 - IoU above this stay unmatched (IoU >= 0.3 is kept)
  std::int64_t max_objects = 0x7fffffff;
  void Check() const;  // the schema's range and max_objects; throws std::invalid_argument
};

// The associator_video2d plugin's option table.
const sdk::OptionSchema<Video2dAssociationOptions>& Video2dAssociationSchema();

class Video2dAssociation {
 public:
  explicit Video2dAssociation(Video2dAssociationOptions options);
  void Run(const sdk::AssociationInput& input, const sdk::ProgressCallback& progress,
           sdk::AssociationResult* out) const;

 private:
  Video2dAssociationOptions options_;
};

}  // namespace ccgs::association
