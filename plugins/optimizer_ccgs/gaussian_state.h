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

// Visits every per-Gaussian array of `s` as f(name, array, row length, zeroed on copy): the one list
// that keeps rows together (Keep, AppendCopies) and that the CUDA trainer mirrors on the device.
template <typename F>
void VisitArrays(GaussianState& s, F&& f) {
  const int k_sh = s.field.sh_coefficients() * 3;
  const int d = s.field.identity_dim;
  f("means", s.field.means, 3, false);
  f("log_scales", s.field.log_scales, 3, false);
  f("rotations", s.field.rotations, 4, false);
  f("opacity_logits", s.field.opacity_logits, 1, false);
  f("sh", s.field.sh, k_sh, false);
  f("identity", s.field.identity, d, false);
  f("labels", s.field.labels, 1, false);
  f("targets", s.targets, 1, false);
  f("plane points", s.planes.points, 3, false);
  f("plane normals", s.planes.normals, 3, false);
  f("plane valid", s.planes.valid, 1, false);
  f("means moments m", s.m_means.m, 3, true);
  f("means moments v", s.m_means.v, 3, true);
  f("log_scales moments m", s.m_log_scales.m, 3, true);
  f("log_scales moments v", s.m_log_scales.v, 3, true);
  f("rotations moments m", s.m_rotations.m, 4, true);
  f("rotations moments v", s.m_rotations.v, 4, true);
  f("opacity moments m", s.m_opacity.m, 1, true);
  f("opacity moments v", s.m_opacity.v, 1, true);
  f("sh moments m", s.m_sh.m, k_sh, true);
  f("sh moments v", s.m_sh.v, k_sh, true);
  f("identity moments m", s.m_identity.m, d, true);
  f("identity moments v", s.m_identity.v, d, true);
  f("grad_accum", s.grad_accum, 1, true);
  f("grad_count", s.grad_count, 1, true);
  f("max_radii", s.max_radii, 1, true);
}


}  // namespace ccgs::optim
