// Everything the optimiser keeps per Gaussian, as parallel flat arrays: the parameters (in an
// sdk::GaussianField), each Gaussian's class, its local plane, the Adam moments of every parameter
// group and the densification statistics. Rows are kept, copied and removed together, so a
// densification step cannot leave the arrays out of step.
#pragma once

#include <cstdint>
#include <vector>

#include "ccgs/sdk/types.h"
#include "plugins/optimizer_ccgs/planes.h"

namespace ccgs::optim {

struct AdamMoments {
  std::vector<float> m, v;
};

struct GaussianState {
  sdk::GaussianField field;            // parameters; sh holds every coefficient of field.sh_degree
  std::vector<std::int32_t> targets;   // [N] class index (into the classifier) of each Gaussian, -1 none
  LocalPlanes planes;                  // [N] local plane of each Gaussian (refitted periodically)
  AdamMoments m_means, m_log_scales, m_rotations, m_opacity, m_sh, m_identity;
  std::vector<float> grad_accum;       // [N] summed NDC-scaled view-space gradient norms
  std::vector<float> grad_count;       // [N] views the Gaussian was visible in since the last densify
  std::vector<float> max_radii;        // [N] largest screen radius seen, px

  std::int64_t size() const { return static_cast<std::int64_t>(field.opacity_logits.size()); }
  // Sizes the moments and statistics to the field (zero) and planes (none) to match the field.
  void ResetAuxiliary();
  void ResetStatistics();
  // Removes the rows whose keep flag is 0.
  void Keep(const std::vector<std::uint8_t>& keep);
  // Appends copies of the given rows (parameters, class and plane copied; moments and statistics
  // zero). Returns the index of the first new row.
  std::int64_t AppendCopies(const std::vector<std::int64_t>& sources);
  // Throws when an array's length disagrees with the Gaussian count (names the array).
  void CheckConsistent() const;
};

}  // namespace ccgs::optim
