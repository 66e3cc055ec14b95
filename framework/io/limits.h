// Resource limits on what an input file may declare, checked before anything is allocated, so a
// hostile or corrupt header ends in one line naming the file instead of minutes of swapping or
// std::bad_alloc. Each limit is generous for real data and can be raised through an environment
// variable (read once, at first use):
//
//   CCGS_MAX_IMAGE_PIXELS     pixels of one image, pointmap or mask         default 268435456 (2^28)
//   CCGS_MAX_TABLE_ROWS       rows of one PLY element (points, Gaussians)   default 268435456 (2^28)
//   CCGS_MAX_MASKS_PER_FRAME  masks (ids) of one frame, from any segmenter    default 1536
//                             (the association takes under 10 s per frame
//                             at the limit on 2 cores at 640x480)
//   CCGS_MAX_FILE_ROWS        lines of one text table (CSV, COLMAP .txt)    default 16777216 (2^24)
//   CCGS_MAX_CONFIG_BYTES     bytes of a scene config, and of its text once
//                             every YAML alias is expanded                  default 1048576 (1 MiB)
//   CCGS_MAX_CONFIG_DEPTH     nesting of maps and lists in a scene config   default 64
//   CCGS_MAX_WORKING_PIXELS   pixels of the working resolution a run uses
//                             (dataset.width x dataset.height, or the
//                             frames' own size)                             default 16777216 (4096²)
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace ccgs::io {

struct ResourceLimits {
  std::uint64_t max_image_pixels = std::uint64_t{1} << 28;
  std::uint64_t max_table_rows = std::uint64_t{1} << 28;
  std::uint64_t max_masks_per_frame = 1536;
  std::uint64_t max_file_rows = std::uint64_t{1} << 24;
  std::uint64_t max_config_bytes = std::uint64_t{1} << 20;
  std::uint64_t max_config_depth = 64;
  std::uint64_t max_working_pixels = std::uint64_t{1} << 24;
};

// The limits in force (defaults, raised or lowered by the environment variables above).
const ResourceLimits& Limits();

// Throws ccgs::InputError "<path>: <what> is <value>, above the limit of <limit> (raise it with
// <variable>)" when value > limit.
void CheckLimit(const std::filesystem::path& path, const std::string& what, std::uint64_t value, std::uint64_t limit,
                const char* variable);
// The image-size check every reader uses: width x height against max_image_pixels (and each side
// against what an int holds).
void CheckImageSize(const std::filesystem::path& path, std::uint64_t width, std::uint64_t height);

}  // namespace ccgs::io
