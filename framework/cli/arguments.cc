#include "framework/cli/arguments.h"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <vector>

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

std::array<float, 3> ParseBackground(const std::string& text, const std::string& option) {
  std::vector<float> values;
  std::stringstream stream(text);
  bool parsed = !text.empty();
  for (std::string item; parsed && std::getline(stream, item, ',');) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    parsed = !item.empty() && *end == '\0' && std::isfinite(v) && v >= 0 && v <= 1;
    values.push_back(static_cast<float>(v));
  }
  parsed = parsed && !text.ends_with(',') && (values.size() == 1 || values.size() == 3);
  if (!parsed) {
    throw UsageError(option + " '" + text + "': expected a grey level or R,G,B, each between 0 and 1, e.g. 0.5 or " +
                     "0.613,0.010,0.398");
  }
  return values.size() == 1 ? std::array<float, 3>{values[0], values[0], values[0]}
                            : std::array<float, 3>{values[0], values[1], values[2]};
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
