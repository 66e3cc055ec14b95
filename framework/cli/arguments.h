// Parsing of option values that several `ccgs` commands share.
#pragma once

#include <string>

namespace ccgs::cli {

struct ImageSize {
  int width = 0;
  int height = 0;
};

// "320x240" -> {320, 240}. Throws ccgs::InputError naming the option when the text is not WxH with
// both sides at least `minimum`.
ImageSize ParseImageSize(const std::string& text, const std::string& option, int minimum = 1);

}  // namespace ccgs::cli
