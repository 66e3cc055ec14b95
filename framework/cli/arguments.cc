#include "framework/cli/arguments.h"

#include <cmath>

#include "framework/core/check.h"

namespace ccgs::cli {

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
