// Parsing of option values that several `ccgs` commands share.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "framework/core/command_line.h"
#include "framework/scene/up_axis.h"

namespace ccgs::cli {

// A bad command-line value (exit 2) and WxH sizes: the ones every ccgs program shares.
using core::ImageSize;
using core::ParseImageSize;
using core::UsageError;

// `--up +z` (or -y, x,y,z …): scene::ParseUpAxis, its problem as a UsageError naming --up.
scene::Vec3d ParseUpOption(const std::string& text);

// A CLI11 check for a number that must be finite and above zero (CLI11's PositiveNumber lets NaN
// and inf through).
CLI::Validator PositiveFinite();

}  // namespace ccgs::cli
