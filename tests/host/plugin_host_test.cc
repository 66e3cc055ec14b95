#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/plugin/plugin_host.h"

using namespace ccgs;
using plugin::Diagnostic;
using plugin::PluginHost;

namespace {

// Captures what the host logs while a test runs.
struct LogCapture {
  std::vector<std::string> lines;
  core::LogSink previous;
  LogCapture() {
    previous = core::SetLogSink([this](core::LogLevel, const std::string& m) { lines.push_back(m); });
  }
  ~LogCapture() { core::SetLogSink(previous); }
};

const Diagnostic* FindDiagnostic(const PluginHost& host, const std::string& file_part) {
  for (const auto& d : host.diagnostics()) {
    if (d.file.string().find(file_part) != std::string::npos) return &d;
  }
  return nullptr;
}

sdk::Frame GradientFrame(int width, int height) {
  sdk::Frame frame;
  frame.index = 0;
  frame.name = "gradient";
  frame.rgb = sdk::ImageRgb8(width, height, 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < 3; ++c) frame.rgb.at(x, y)[c] = static_cast<std::uint8_t>(x * 255 / (width - 1));
  return frame;
}

}  // namespace

TEST(PluginHost, LoadsGoodPluginsOfEveryKindAndSkipsDuplicateId) {
  LogCapture log;
  PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  std::vector<std::string> ids;
  for (const auto& p : host.plugins()) ids.push_back(p.id);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::string>{"org.ccgs.test.associator", "org.ccgs.test.needs_model",
                                           "org.ccgs.test.optimizer", "org.ccgs.test.pointmap",
                                           "org.ccgs.test.segmenter"}));
  const plugin::PluginInfo* seg = host.Find("org.ccgs.test.segmenter");
  ASSERT_NE(seg, nullptr);
  EXPECT_EQ(seg->kind, "segmenter");
  EXPECT_EQ(seg->version, "1.0.0");
  EXPECT_EQ(seg->abi_version, sdk::kAbiVersion);
  EXPECT_EQ(seg->api_version, sdk::kApiVersion);
  EXPECT_EQ(seg->abi.Difference(plugin::AbiFacts::ThisLibrary()), "");
  EXPECT_EQ(seg->abi.compiler, plugin::AbiFacts::ThisLibrary().compiler);
  ASSERT_EQ(seg->options.size(), 1u);
  EXPECT_EQ(seg->options[0].HelpLine(), "levels=4: number of brightness bands");
  EXPECT_EQ(seg->options[0].TypeName(), "int64");
  EXPECT_EQ(seg->options[0].RangeText(), "[2, 64]");
  EXPECT_EQ(seg->file.filename(), "libccgs_test_segmenter.so");

  const Diagnostic* dup = FindDiagnostic(host, "libccgs_test_zz_duplicate.so");
  ASSERT_NE(dup, nullptr);
  EXPECT_EQ(dup->level, Diagnostic::Level::kSkipped);
  EXPECT_NE(dup->message.find("org.ccgs.test.segmenter is already provided by"), std::string::npos) << dup->message;
  EXPECT_NE(dup->message.find("libccgs_test_segmenter.so"), std::string::npos) << dup->message;
  EXPECT_EQ(host.diagnostics().size(), 1u);
  EXPECT_EQ(log.lines.size(), 1u);
}

TEST(PluginHost, RefusesMismatchesNamingFileAndBothVersionsAndKeepsGoing) {
  LogCapture log;
  PluginHost host;
  host.ScanFolders({CCGS_TEST_BAD_PLUGINS, CCGS_TEST_GOOD_PLUGINS});
  // The good folder after the bad one still loads completely.
  EXPECT_EQ(host.plugins().size(), 5u);
  for (const auto& p : host.plugins()) EXPECT_EQ(p.file.parent_path().filename(), "good");

  const std::string bad = CCGS_TEST_BAD_PLUGINS;
  auto message_of = [&](const std::string& file, Diagnostic::Level level) {
    const Diagnostic* d = FindDiagnostic(host, file);
    if (!d) return std::string("no diagnostic");
    EXPECT_EQ(d->level, level) << d->message;
    return d->message;
  };
  EXPECT_EQ(message_of("libccgs_test_other_abi.so", Diagnostic::Level::kRefused),
            bad + "/libccgs_test_other_abi.so: refused: built for ABI version " + std::to_string(sdk::kAbiVersion + 98) +
                ", this host needs ABI version " + std::to_string(sdk::kAbiVersion));
  EXPECT_EQ(message_of("libccgs_test_other_stdlib.so", Diagnostic::Level::kRefused),
            bad + "/libccgs_test_other_stdlib.so (org.ccgs.test.other_stdlib): refused: built with standard library "
                  "libc++, this host with libstdc++");
  EXPECT_EQ(message_of("libccgs_test_newer_api.so", Diagnostic::Level::kRefused),
            bad + "/libccgs_test_newer_api.so (org.ccgs.test.newer_api): refused: built against API version " +
                std::to_string(sdk::kApiVersion + 1) + ", this host supports up to API version " +
                std::to_string(sdk::kApiVersion));
  EXPECT_EQ(message_of("libccgs_test_no_entry_point.so", Diagnostic::Level::kSkipped),
            bad + "/libccgs_test_no_entry_point.so: no ccgs_plugin_descriptor entry point, not a ccgs plugin, skipped");
  EXPECT_EQ(message_of("libnot_a_library.so", Diagnostic::Level::kSkipped),
            bad + "/libnot_a_library.so: not a loadable library, skipped (not an ELF file)");

  // Five from the bad folder, plus the duplicate id in the good one.
  EXPECT_EQ(host.diagnostics().size(), 6u);
  EXPECT_EQ(log.lines.size(), 6u);
  EXPECT_EQ(host.Find("org.ccgs.test.other_abi"), nullptr);
}

// A folder a user broke: a truncated copy of a plugin (dlopen of it dies of SIGBUS), a symlink
// loop, a dangling link — each skipped with one line; the good plugin beside them loads.
TEST(PluginHost, BrokenFilesInAFolderAreSkippedNotFatal) {
  namespace fs = std::filesystem;
  LogCapture log;
  const fs::path dir = fs::temp_directory_path() / ("ccgs_broken_plugins_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path good = fs::path(CCGS_TEST_GOOD_PLUGINS) / "libccgs_test_segmenter.so";
  fs::copy_file(good, dir / "libgood.so");
  fs::copy_file(good, dir / "libtruncated.so");
  const auto truncated_size = fs::file_size(good) / 2;
  fs::resize_file(dir / "libtruncated.so", truncated_size);
  fs::create_symlink("libloop_b.so", dir / "libloop_a.so");
  fs::create_symlink("libloop_a.so", dir / "libloop_b.so");
  fs::create_symlink("missing.so", dir / "libdangling.so");
  PluginHost host;
  host.ScanFolders({dir});
  ASSERT_EQ(host.plugins().size(), 1u);
  EXPECT_EQ(host.plugins()[0].file, dir / "libgood.so");
  const std::string d = dir.string();
  std::vector<std::string> messages;
  for (const auto& diagnostic : host.diagnostics()) {
    EXPECT_EQ(diagnostic.level, Diagnostic::Level::kSkipped) << diagnostic.message;
    messages.push_back(diagnostic.message);
  }
  std::sort(messages.begin(), messages.end());
  ASSERT_EQ(messages.size(), 4u);
  EXPECT_EQ(messages[0], d + "/libdangling.so: cannot be read, skipped (No such file or directory)");
  EXPECT_EQ(messages[1], d + "/libloop_a.so: cannot be read, skipped (Too many levels of symbolic links)");
  EXPECT_EQ(messages[2], d + "/libloop_b.so: cannot be read, skipped (Too many levels of symbolic links)");
  const std::string prefix = d + "/libtruncated.so: not a loadable library, skipped (truncated: segment ";
  const std::string suffix = ", the file has " + std::to_string(truncated_size) + " bytes)";
  EXPECT_EQ(messages[3].rfind(prefix, 0), 0u) << messages[3];
  EXPECT_EQ(messages[3].substr(messages[3].size() - std::min(messages[3].size(), suffix.size())), suffix) << messages[3];
  EXPECT_EQ(log.lines.size(), 4u);
  fs::remove_all(dir);
}

TEST(PluginHost, HostWithNewerApiAcceptsOlderPluginButNotOtherAbi) {
  LogCapture log;
  plugin::HostRequirements newer = plugin::HostRequirements::ThisLibrary();
  newer.api_version = sdk::kApiVersion + 1;
  PluginHost host(newer);
  host.ScanFolders({CCGS_TEST_BAD_PLUGINS});
  EXPECT_NE(host.Find("org.ccgs.test.newer_api"), nullptr);  // API negotiates downward
  EXPECT_EQ(host.Find("org.ccgs.test.other_abi"), nullptr);
}

TEST(PluginHost, FactoryFailuresAreErrorsNotCrashes) {
  LogCapture log;
  PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS, CCGS_TEST_THROWING_PLUGINS});
  auto error = [&](const std::string& id, const plugin::OptionMap& options) {
    try {
      host.CreateSegmenter(id, options);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("created");
  };
  // The host checks against the plugin's table before calling its factory.
  EXPECT_EQ(error("org.ccgs.test.needs_model", {}), "plugin 'org.ccgs.test.needs_model': option 'model' is required: weights file");
  EXPECT_EQ(error("org.ccgs.test.segmenter", {{"levles", "3"}}),
            "plugin 'org.ccgs.test.segmenter': option 'levles' is not an option of org.ccgs.test.segmenter (its options: "
            "levels); did you mean 'levels'?");
  EXPECT_EQ(error("org.ccgs.test.segmenter", {{"levels", "100"}}),
            "plugin 'org.ccgs.test.segmenter': option 'levels' must be an integer in [2, 64], got '100'");
  EXPECT_EQ(error("org.ccgs.test.segmenter", {{"levels", plugin::OptionValue::List({"3", "4"})}}),
            "plugin 'org.ccgs.test.segmenter': option 'levels' must be a single value (an integer in [2, 64]), not a list");
  // A factory that throws from its constructor, and one that throws across the boundary.
  const std::string needs_model = host.Find("org.ccgs.test.needs_model")->file.string();
  EXPECT_EQ(error("org.ccgs.test.needs_model", {{"model", "w.bin"}}),
            "plugin 'org.ccgs.test.needs_model' (" + needs_model + "): cannot create: option 'model': cannot read 'w.bin'");
  const std::string throwing = host.Find("org.ccgs.test.throwing_factory")->file.string();
  EXPECT_EQ(error("org.ccgs.test.throwing_factory", {}),
            "plugin 'org.ccgs.test.throwing_factory' (" + throwing + "): factory threw an exception");
  EXPECT_THROW(host.CreateSegmenter("org.ccgs.test.associator"), InputError);  // wrong kind
  try {
    host.CreateSegmenter("org.example.missing");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("available: org.ccgs.test.needs_model, org.ccgs.test.segmenter"),
              std::string::npos)
        << e.what();
  }
}

TEST(PluginHost, ObjectsKeepTheirLibraryLoaded) {
  LogCapture log;
  std::shared_ptr<sdk::Segmenter> segmenter;
  {
    PluginHost host;
    host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
    segmenter = host.CreateSegmenter("org.ccgs.test.segmenter", {{"levels", "4"}});
  }  // the host (and its own reference to the library) is gone
  const sdk::Frame frame = GradientFrame(64, 8);
  sdk::MaskSet masks;
  const sdk::Status status = segmenter->Segment(frame, &masks);
  ASSERT_TRUE(status.ok()) << status.message();
  ASSERT_EQ(masks.masks.size(), 3u);  // bands 1..3 of 4
  EXPECT_EQ(masks.masks[0].id, 1);
  EXPECT_EQ(masks.masks[0].area + masks.masks[1].area + masks.masks[2].area + 16 * 8, 64 * 8);
  EXPECT_EQ(*masks.labels.at(0, 0), 0);
  EXPECT_EQ(*masks.labels.at(63, 7), 3);
}

TEST(PluginHost, CheckOptionsReportsEveryProblemWithoutCreating) {
  LogCapture log;
  PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  const auto problems = host.CheckOptions(
      "org.ccgs.test.optimizer", {{"iterations", "99999999999"}, {"scale", "0"}, {"weights", plugin::OptionValue::List({"1", "x"})}, {"sclae", "1"}});
  ASSERT_EQ(problems.size(), 4u);
  EXPECT_EQ(problems[0].key, "iterations");
  EXPECT_EQ(problems[0].message, "must be an integer in [0, 1000000], got '99999999999'");
  EXPECT_EQ(problems[1].message, "must be a number > 0, got '0'");
  EXPECT_EQ(problems[2].key, "sclae");
  EXPECT_EQ(problems[2].message, "is not an option of org.ccgs.test.optimizer (its options: iterations, scale, weights); did you "
                                    "mean 'scale'?");
  EXPECT_EQ(problems[3].message, "element 2 must be a number, got 'x'");
  EXPECT_TRUE(host.CheckOptions("org.ccgs.test.optimizer", {{"weights", "2"}}).empty());
}

TEST(PluginHost, ListOptionsReachThePluginElementByElement) {
  LogCapture log;
  PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  const auto optimizer = host.CreateOptimizer(
      "org.ccgs.test.optimizer", {{"iterations", "2"}, {"weights", plugin::OptionValue::List({"0.5", "2", "1e-3"})}});
  sdk::SegmentedPointCloud cloud;
  cloud.xyz = {0, 0, 0};
  cloud.rgb = {10, 20, 30};
  cloud.labels = {1};
  sdk::GaussianField field;
  sdk::StageSummary summary;
  const sdk::Status status = optimizer->Optimize({{}, {}, &cloud}, {}, &field, &summary);
  ASSERT_TRUE(status.ok()) << status.message();
  const sdk::Figures expected = {{"iterations", 2}, {"gaussians", 1}, {"weight_0", 0.5}, {"weight_1", 2}, {"weight_2", 1e-3}};
  EXPECT_EQ(summary.figures, expected);
}

TEST(PluginHost, SearchPathOrderIsInstallThenEnvironmentThenExtra) {
  setenv("CCGS_PLUGIN_PATH", "/env/a::/env/b", 1);
  const auto path = PluginHost::SearchPath("/install/plugins", {"/extra"});
  unsetenv("CCGS_PLUGIN_PATH");
  ASSERT_EQ(path.size(), 4u);
  EXPECT_EQ(path[0], "/install/plugins");
  EXPECT_EQ(path[1], "/env/a");
  EXPECT_EQ(path[2], "/env/b");
  EXPECT_EQ(path[3], "/extra");
}
