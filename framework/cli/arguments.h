// Parsing of option values that several `ccgs` commands share.
#pragma once

#include <CLI/CLI.hpp>
#include <array>
#include <string>

#include "framework/core/command_line.h"
#include "framework/io/dataset.h"
#include "framework/scene/up_axis.h"

namespace ccgs::cli {

// A bad command-line value (exit 2) and WxH sizes: the ones every ccgs program shares.
using core::ImageSize;
using core::ParseImageSize;
using core::UsageError;

// The options of the dataset at `path` as `ccgs info` and `ccgs eval field` open it: every
// `test_every`-th frame held out, an instance ground truth in place of the dataset's own (empty:
// its own), and `size` (--size WxH, empty: the dataset's own resolution).
io::DatasetOptions DatasetOptionsOf(const std::string& path, int test_every, const std::string& instance_ground_truth,
                                    const std::string& size);

// `--background 0.5` (a grey level) or `--background 0.613,0.010,0.398` (R,G,B), each in [0, 1].
// Throws UsageError naming the option otherwise.
std::array<float, 3> ParseBackground(const std::string& text, const std::string& option = "--background");

// `--up +z` (or -y, x,y,z …): scene::ParseUpAxis, its problem as a UsageError naming --up.
scene::Vec3d ParseUpOption(const std::string& text);

// A CLI11 check for a number that must be finite and above zero (CLI11's PositiveNumber lets NaN
// and inf through).
CLI::Validator PositiveFinite();

}  // namespace ccgs::cli
