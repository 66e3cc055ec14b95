#include "framework/cli/arguments.h"

#include <cmath>

#include "framework/core/check.h"

namespace ccgs::cli {

io::DatasetOptions DatasetOptionsOf(const std::string& path, int test_every, const std::string& instance_ground_truth,
                                    const std::string& size) {
  io::DatasetOptions options;
  options.path = path;
  options.test_every = test_every;
  options.instance_ground_truth = instance_ground_truth;
  if (!size.empty()) {
    const ImageSize parsed = ParseImageSize(size, "--size");
    options.width = parsed.width;
    options.height = parsed.height;
  }
  return options;
}

scene::Vec3d ParseUpOption(const std::string& text) {
  try {
    return scene::ParseUpAxis(text, "--up");
  } catch (const UsageError&) {
    throw;
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
}

CLI::Validator PositiveFinite() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0;
        if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value) || value <= 0) {
          return "expected a finite number above 0, got " + text;
        }
        return "";
      },
      "POSITIVE");
}

}  // namespace ccgs::cli
