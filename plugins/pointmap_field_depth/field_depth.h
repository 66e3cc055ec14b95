// Pointmaps rendered from an existing Gaussian field: the expected depth of the field from each
// camera (alpha-weighted camera z divided by the accumulated alpha, from the project's
// rasteriser) back-projected into world points, with the accumulated alpha as confidence. The
// body of the org.ccgs.pointmap.field_depth plugin: association then needs neither sensor depth
// nor DUSt3R pointmaps when a field exists.
#pragma once

#include <string>

#include "ccgs/sdk/options.h"
#include "ccgs/sdk/types.h"

namespace ccgs::field_depth {

struct FieldDepthOptions {
  std::string field;       // the 3DGS PLY (required; the scene config's `field:` fills it)
  double min_alpha = 0.5;  // pixels whose accumulated alpha is below get no point (confidence 0)
  void Check() const;      // the schema's ranges; throws std::invalid_argument
};

const sdk::OptionSchema<FieldDepthOptions>& FieldDepthSchema();

// The pointmap of `field` seen by `camera` (at the camera's resolution).
sdk::Pointmap FieldPointmap(const sdk::GaussianField& field, const sdk::Camera& camera, double min_alpha);

}  // namespace ccgs::field_depth
