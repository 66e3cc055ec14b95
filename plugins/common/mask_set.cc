#include "plugins/common/mask_set.h"

#include <algorithm>
#include <map>
#include <sstream>
#include <unordered_map>

#include "framework/core/check.h"

namespace ccgs::plugins {

sdk::MaskSet MakeMaskSet(sdk::frame_t frame, sdk::LabelImage labels) {
  sdk::MaskSet set;
  set.frame = frame;
  std::map<sdk::label_t, std::int64_t> areas;
  sdk::label_t run_label = sdk::kNoObject;
  std::int64_t run = 0;
  for (sdk::label_t l : labels.pixels) {
    if (l == run_label) {
      ++run;
      continue;
    }
    if (run_label != sdk::kNoObject) areas[run_label] += run;
    run_label = l;
    run = 1;
  }
  if (run_label != sdk::kNoObject) areas[run_label] += run;
  for (const auto& [id, area] : areas) set.masks.push_back({id, 1.0f, area});
  set.labels = std::move(labels);
  return set;
}

std::string DescribeFrame(const sdk::Frame& frame) {
  std::ostringstream out;
  out << "frame " << frame.index;
  if (!frame.name.empty()) out << " ('" << frame.name << "')";
  return out.str();
}

void CheckMaskSet(const sdk::Frame& frame, int width, int height, const sdk::MaskSet& masks, bool* empty) {
  *empty = masks.labels.pixels.empty();
  if (*empty) return;
  const sdk::LabelImage& l = masks.labels;
  CCGS_CHECK_INPUT(l.channels == 1, DescribeFrame(frame) << ": mask label image has " << l.channels
                                                         << " channels, expected 1");
  CCGS_CHECK_INPUT(l.width == width && l.height == height,
                   DescribeFrame(frame) << ": masks are " << l.width << "x" << l.height << " but the frame is "
                                        << width << "x" << height);
  CCGS_CHECK_INPUT(l.pixels.size() == l.pixel_count(),
                   DescribeFrame(frame) << ": mask buffer holds " << l.pixels.size() << " values for "
                                        << l.width << "x" << l.height);
  const auto lowest = *std::min_element(l.pixels.begin(), l.pixels.end());
  CCGS_CHECK_INPUT(lowest >= 0, DescribeFrame(frame) << ": mask id " << lowest << " is negative");
}

std::vector<sdk::label_t> LocalIndices(const sdk::LabelImage& labels, std::vector<int>* local) {
  std::vector<sdk::label_t> ids;
  for (sdk::label_t l : labels.pixels) {
    if (l != sdk::kNoObject && (ids.empty() || ids.back() != l)) ids.push_back(l);
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::unordered_map<sdk::label_t, int> index;
  index.reserve(ids.size() * 2);
  for (std::size_t i = 0; i < ids.size(); ++i) index.emplace(ids[i], static_cast<int>(i));
  local->resize(labels.pixels.size());
  sdk::label_t last = sdk::kNoObject;
  int last_index = -1;
  for (std::size_t i = 0; i < labels.pixels.size(); ++i) {
    const sdk::label_t l = labels.pixels[i];
    if (l != last) {
      last = l;
      last_index = l == sdk::kNoObject ? -1 : index.at(l);
    }
    (*local)[i] = last_index;
  }
  return ids;
}

}  // namespace ccgs::plugins
