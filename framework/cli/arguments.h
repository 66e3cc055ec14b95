// Parsing of option values that several `ccgs` commands share.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "framework/core/check.h"
#include "framework/scene/up_axis.h"

namespace ccgs::cli {

// A bad command-line value: the tool exits with 2 (usage error) instead of 1. The message names
// the option as the user typed it.
class UsageError : public InputError {
 public:
  using InputError::InputError;
};

struct ImageSize {
  int width = 0;
  int height = 0;
};

// "320x240" -> {320, 240}. Throws UsageError naming the option when the text is not WxH with both
// sides between `minimum` and `maximum`.
ImageSize ParseImageSize(const std::string& text, const std::string& option, int minimum = 1, int maximum = 16384);

// `--up +z` (or -y, x,y,z …): scene::ParseUpAxis, its problem as a UsageError naming --up.
scene::Vec3d ParseUpOption(const std::string& text);

// A CLI11 check for a number that must be finite and above zero (CLI11's PositiveNumber lets NaN
// and inf through).
CLI::Validator PositiveFinite();

}  // namespace ccgs::cli
