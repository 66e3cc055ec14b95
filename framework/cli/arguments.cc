#include "framework/cli/arguments.h"

#include <cmath>
#include <sstream>

#include "framework/core/check.h"

namespace ccgs::cli {

ImageSize ParseImageSize(const std::string& text, const std::string& option, int minimum, int maximum) {
  ImageSize size;
  char x = 0;
  std::istringstream stream(text);
  const bool parsed = (stream >> size.width >> x >> size.height) && x == 'x' && stream.peek() == EOF;
  if (!parsed || size.width < minimum || size.height < minimum || size.width > maximum || size.height > maximum) {
    throw UsageError(option + " '" + text + "': expected WxH with both sides between " + std::to_string(minimum) +
                     " and " + std::to_string(maximum) + ", e.g. 320x240");
  }
  return size;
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
