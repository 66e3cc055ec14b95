#include "plugins/association/video2d_association.h"

#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/core/timer.h"
#include "framework/algorithms/linear_assignment.h"
#include "plugins/common/frame_samples.h"
#include "plugins/common/mask_set.h"

namespace ccgs::association {

const sdk::OptionSchema<Video2dAssociationOptions>& Video2dAssociationSchema() {
  static const sdk::OptionSchema<Video2dAssociationOptions> schema{
      sdk::Number("max_cost", &Video2dAssociationOptions::max_cost, sdk::Fraction(),
                  "pairs with 1 - IoU above this stay unmatched (new id)")};
  return schema;
}

void Video2dAssociationOptions::Check() const {
  Video2dAssociationSchema().Check(*this);
  if (max_objects < 1 || max_objects > sdk::kMaxLabel) {
    throw std::invalid_argument("video2d association option 'max_objects' must be in [1, 2^31 - 1]");
  }
}

Video2dAssociation::Video2dAssociation(Video2dAssociationOptions options) : options_(options) { options_.Check(); }

void Video2dAssociation::Run(const sdk::AssociationInput& input, const sdk::ProgressCallback& progress,
                             sdk::AssociationResult* out) const {
  const core::Timer timer;
  const std::size_t n = input.frames.size();
  CCGS_CHECK_INPUT(input.masks.size() == n, "association: " << n << " frames but " << input.masks.size()
                                                             << " mask sets");
  *out = sdk::AssociationResult{};
  out->masks.resize(n);
  std::int64_t next_id = 1;
  std::vector<int> prev_local;
  std::vector<sdk::label_t> prev_global;  // per previous local mask
  std::vector<std::int64_t> prev_area;
  bool stopped = false;
  std::size_t processed = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const sdk::Frame& frame = input.frames[t];
    const auto [width, height] = plugins::FrameSize(frame);
    bool empty = false;
    plugins::CheckMaskSet(frame, width, height, input.masks[t], &empty);
    if (empty) CCGS_WARN("association: " << plugins::DescribeFrame(frame) << " has no masks");
    std::vector<int> local;
    const std::vector<sdk::label_t> ids =
        empty ? std::vector<sdk::label_t>{} : plugins::LocalIndices(input.masks[t].labels, &local);
    if (empty) local.assign(static_cast<std::size_t>(width) * height, -1);
    const int rows = static_cast<int>(ids.size());
    std::vector<std::int64_t> area(rows, 0);
    for (int m : local) {
      if (m >= 0) ++area[m];
    }
    std::vector<sdk::label_t> global(rows, sdk::kNoObject);
    const int cols = static_cast<int>(prev_global.size());
    if (rows > 0 && cols > 0 && prev_local.size() == local.size()) {
      std::vector<std::int64_t> inter(static_cast<std::size_t>(rows) * cols, 0);
      for (std::size_t p = 0; p < local.size(); ++p) {
        if (local[p] >= 0 && prev_local[p] >= 0) ++inter[static_cast<std::size_t>(local[p]) * cols + prev_local[p]];
      }
      std::vector<double> cost(inter.size());
      for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
          const std::size_t k = static_cast<std::size_t>(r) * cols + c;
          cost[k] = 1.0 - static_cast<double>(inter[k]) / static_cast<double>(area[r] + prev_area[c] - inter[k]);
        }
      }
      const std::vector<int> match = algorithms::SolvePartialAssignment(cost, rows, cols, options_.max_cost);
      for (int r = 0; r < rows; ++r) {
        if (match[r] != algorithms::kUnassigned) global[r] = prev_global[match[r]];
      }
    }
    for (int r = 0; r < rows; ++r) {
      if (global[r] != sdk::kNoObject) continue;
      CCGS_CHECK_INPUT(next_id <= options_.max_objects,
                       plugins::DescribeFrame(frame) << ": more than " << options_.max_objects
                                            << " objects: the association ran out of object ids (label_t)");
      global[r] = static_cast<sdk::label_t>(next_id++);
    }
    sdk::LabelImage labels(width, height, 1, sdk::kNoObject);
    for (std::size_t p = 0; p < local.size(); ++p) {
      if (local[p] >= 0) labels.pixels[p] = global[local[p]];
    }
    out->masks[t] = plugins::MakeMaskSet(frame.index, std::move(labels));
    prev_local = std::move(local);
    prev_global = std::move(global);
    prev_area = std::move(area);
    processed = t + 1;
    if (!sdk::ReportProgress(progress, {"associate", static_cast<std::int64_t>(t + 1), static_cast<std::int64_t>(n), {}})) {
      stopped = true;
      break;
    }
  }
  for (std::size_t t = processed; t < n; ++t) out->masks[t].frame = input.frames[t].index;
  const double seconds = timer.Seconds();
  out->summary.stopped_early = stopped;
  out->summary.figures = {{"frames", static_cast<double>(processed)},
                          {"objects", static_cast<double>(next_id - 1)},
                          {"seconds", seconds},
                          {"ms_per_frame", processed ? 1e3 * seconds / processed : 0.0}};
  std::ostringstream brief;
  brief << (next_id - 1) << " objects over " << processed << " frames (2D IoU between consecutive frames)";
  out->summary.brief = brief.str();
}

}  // namespace ccgs::association
