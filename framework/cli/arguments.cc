#include "framework/cli/arguments.h"

#include <sstream>

#include "framework/core/check.h"

namespace ccgs::cli {

ImageSize ParseImageSize(const std::string& text, const std::string& option, int minimum) {
  ImageSize size;
  char x = 0;
  std::istringstream stream(text);
  CCGS_CHECK_INPUT((stream >> size.width >> x >> size.height) && x == 'x' && stream.peek() == EOF &&
                       size.width >= minimum && size.height >= minimum,
                   option << " '" << text << "': expected WxH with both sides at least " << minimum
                          << ", e.g. 320x240");
  return size;
}

}  // namespace ccgs::cli
