#include "plugins/common/frame_samples.h"

#include <algorithm>
#include <cmath>

#include "framework/core/check.h"
#include "plugins/common/mask_set.h"

namespace ccgs::plugins {

std::pair<int, int> FrameSize(const sdk::Frame& frame) {
  if (frame.camera.width > 0 && frame.camera.height > 0) return {frame.camera.width, frame.camera.height};
  return {frame.rgb.width, frame.rgb.height};
}

FrameSamples SampleFrame(const sdk::Frame& frame, const sdk::MaskSet& masks, const sdk::Pointmap& pointmap,
                         int stride, double min_confidence) {
  FrameSamples f;
  auto [width, height] = FrameSize(frame);
  CCGS_CHECK_INPUT(width > 0 && height > 0, DescribeFrame(frame) << ": the frame has no size (no camera, no image)");
  CheckMaskSet(frame, width, height, masks, &f.no_masks);
  CCGS_CHECK_INPUT(pointmap.width == width && pointmap.height == height,
                   DescribeFrame(frame) << ": pointmap is " << pointmap.width << "x" << pointmap.height
                                        << " but the frame is " << width << "x" << height);
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  CCGS_CHECK_INPUT(pointmap.xyz.size() == pixels * 3, DescribeFrame(frame) << ": pointmap holds " << pointmap.xyz.size()
                                                                           << " floats, expected " << pixels * 3);
  CCGS_CHECK_INPUT(pointmap.confidence.empty() || pointmap.confidence.size() == pixels,
                   DescribeFrame(frame) << ": pointmap confidence holds " << pointmap.confidence.size()
                                        << " values, expected " << pixels);
  f.width = width;
  f.height = height;
  f.stride = stride;
  f.grid_width = (width + stride - 1) / stride;
  f.grid_height = (height + stride - 1) / stride;
  if (f.no_masks) {
    f.local.assign(pixels, -1);
  } else {
    f.ids = LocalIndices(masks.labels, &f.local);
  }
  f.mask_size.assign(f.ids.size(), 0);
  std::vector<int> cell_mask(f.cell_count(), -1);
  for (int gy = 0; gy < f.grid_height; ++gy) {
    for (int gx = 0; gx < f.grid_width; ++gx) {
      const int cell = gy * f.grid_width + gx;
      const int p = gy * stride * width + gx * stride;
      const int m = f.local[p];
      cell_mask[cell] = m;
      const float* xyz = &pointmap.xyz[static_cast<std::size_t>(p) * 3];
      if (!pointmap.confidence.empty() && !(pointmap.confidence[p] > min_confidence)) continue;
      if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2])) {
        ++f.non_finite;
        continue;
      }
      f.samples.push_back(cell);
      f.sample_pixel.push_back(p);
      f.sample_mask.push_back(m);
      if (m >= 0) ++f.mask_size[m];
    }
  }
  // Touching masks on the grid (right and down neighbours).
  std::vector<std::uint64_t> pairs;
  for (int gy = 0; gy < f.grid_height; ++gy) {
    for (int gx = 0; gx < f.grid_width; ++gx) {
      const int m = cell_mask[gy * f.grid_width + gx];
      if (m < 0) continue;
      const int right = gx + 1 < f.grid_width ? cell_mask[gy * f.grid_width + gx + 1] : -1;
      const int down = gy + 1 < f.grid_height ? cell_mask[(gy + 1) * f.grid_width + gx] : -1;
      for (int other : {right, down}) {
        if (other >= 0 && other != m) {
          pairs.push_back((static_cast<std::uint64_t>(std::min(m, other)) << 32) | std::max(m, other));
        }
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  for (std::uint64_t key : pairs) f.touching.emplace_back(static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu));
  return f;
}

double MedianSampleSpacing(const FrameSamples& f, const sdk::Pointmap& pointmap) {
  std::vector<int> sample_of(f.cell_count(), -1);
  for (std::size_t s = 0; s < f.samples.size(); ++s) sample_of[f.samples[s]] = static_cast<int>(s);
  std::vector<float> spacing;
  for (std::size_t s = 0; s < f.samples.size(); ++s) {
    const int cell = f.samples[s];
    if ((cell + 1) % f.grid_width == 0 || sample_of[cell + 1] < 0) continue;
    const float* a = &pointmap.xyz[static_cast<std::size_t>(f.sample_pixel[s]) * 3];
    const float* b = &pointmap.xyz[static_cast<std::size_t>(f.sample_pixel[sample_of[cell + 1]]) * 3];
    const float d = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    if (d > 0) spacing.push_back(d);
  }
  if (spacing.empty()) return 0.0;
  std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
  return spacing[spacing.size() / 2];
}

}  // namespace ccgs::plugins
