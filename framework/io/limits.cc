#include "framework/io/limits.h"

#include <climits>
#include <cstdlib>
#include <string>

#include "framework/core/check.h"
#include "framework/core/log.h"

namespace ccgs::io {
namespace {

void FromEnvironment(const char* variable, std::uint64_t* value) {
  const char* text = std::getenv(variable);
  if (!text || !*text) return;
  char* end = nullptr;
  errno = 0;
  const unsigned long long parsed = std::strtoull(text, &end, 10);
  if (errno != 0 || *end != '\0' || parsed == 0 || text[0] == '-') {
    CCGS_WARN(variable << "='" << text << "' is not a positive integer; keeping the default " << *value);
    return;
  }
  *value = parsed;
}

}  // namespace

const ResourceLimits& Limits() {
  static const ResourceLimits limits = [] {
    ResourceLimits l;
    FromEnvironment("CCGS_MAX_IMAGE_PIXELS", &l.max_image_pixels);
    FromEnvironment("CCGS_MAX_TABLE_ROWS", &l.max_table_rows);
    FromEnvironment("CCGS_MAX_MASKS_PER_FRAME", &l.max_masks_per_frame);
    FromEnvironment("CCGS_MAX_FILE_ROWS", &l.max_file_rows);
    FromEnvironment("CCGS_MAX_CONFIG_BYTES", &l.max_config_bytes);
    FromEnvironment("CCGS_MAX_CONFIG_DEPTH", &l.max_config_depth);
    FromEnvironment("CCGS_MAX_WORKING_PIXELS", &l.max_working_pixels);
    return l;
  }();
  return limits;
}

void CheckLimit(const std::filesystem::path& path, const std::string& what, std::uint64_t value, std::uint64_t limit,
                const char* variable) {
  CCGS_CHECK_INPUT(value <= limit, path.string() << ": " << what << " is " << value << ", above the limit of " << limit
                                                 << " (raise it with " << variable << ")");
}

void CheckImageSize(const std::filesystem::path& path, std::uint64_t width, std::uint64_t height) {
  CCGS_CHECK_INPUT(width <= INT_MAX && height <= INT_MAX,
                   path.string() << ": image size " << width << "x" << height << " is too large");
  CheckLimit(path, "the image size " + std::to_string(width) + "x" + std::to_string(height) + " in pixels",
             width * height, Limits().max_image_pixels, "CCGS_MAX_IMAGE_PIXELS");
}

}  // namespace ccgs::io
