#include <gtest/gtest.h>

#include <algorithm>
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
  EXPECT_EQ(seg->toolchain, sdk::kToolchain);
  EXPECT_EQ(seg->options_help, "levels=4: number of brightness bands");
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

  const Diagnostic* abi = FindDiagnostic(host, "libccgs_test_other_abi.so");
  ASSERT_NE(abi, nullptr);
  EXPECT_EQ(abi->level, Diagnostic::Level::kRefused);
  const std::string expected_abi = "built for ABI version " + std::to_string(sdk::kAbiVersion + 98) +
                                   ", this host needs ABI version " + std::to_string(sdk::kAbiVersion);
  EXPECT_NE(abi->message.find(expected_abi), std::string::npos) << abi->message;
  EXPECT_NE(abi->message.find(std::string(CCGS_TEST_BAD_PLUGINS) + "/libccgs_test_other_abi.so"), std::string::npos);

  const Diagnostic* toolchain = FindDiagnostic(host, "libccgs_test_other_toolchain.so");
  ASSERT_NE(toolchain, nullptr);
  EXPECT_EQ(toolchain->level, Diagnostic::Level::kRefused);
  EXPECT_NE(toolchain->message.find("built with toolchain msvc-1900/msvcstl, this host needs " +
                                    std::string(sdk::kToolchain)),
            std::string::npos)
      << toolchain->message;

  const Diagnostic* api = FindDiagnostic(host, "libccgs_test_newer_api.so");
  ASSERT_NE(api, nullptr);
  EXPECT_EQ(api->level, Diagnostic::Level::kRefused);
  EXPECT_NE(api->message.find("built against API version " + std::to_string(sdk::kApiVersion + 1) +
                              ", this host supports up to API version " + std::to_string(sdk::kApiVersion)),
            std::string::npos)
      << api->message;

  const Diagnostic* no_entry = FindDiagnostic(host, "libccgs_test_no_entry_point.so");
  ASSERT_NE(no_entry, nullptr);
  EXPECT_EQ(no_entry->level, Diagnostic::Level::kSkipped);
  EXPECT_NE(no_entry->message.find("no ccgs_plugin_descriptor entry point"), std::string::npos);

  const Diagnostic* garbage = FindDiagnostic(host, "libnot_a_library.so");
  ASSERT_NE(garbage, nullptr);
  EXPECT_EQ(garbage->level, Diagnostic::Level::kSkipped);
  EXPECT_NE(garbage->message.find("not a loadable library"), std::string::npos) << garbage->message;

  // Five from the bad folder, plus the duplicate id in the good one.
  EXPECT_EQ(host.diagnostics().size(), 6u);
  EXPECT_EQ(log.lines.size(), 6u);
  EXPECT_EQ(host.Find("org.ccgs.test.other_abi"), nullptr);
}

TEST(PluginHost, HostWithNewerApiAcceptsOlderPluginButNotOtherAbi) {
  LogCapture log;
  plugin::HostRequirements newer;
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
  try {
    host.CreateSegmenter("org.ccgs.test.needs_model");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("plugin 'org.ccgs.test.needs_model'"), std::string::npos) << m;
    EXPECT_NE(m.find("option 'model' is required"), std::string::npos) << m;
  }
  try {
    host.CreateSegmenter("org.ccgs.test.throwing_factory");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("factory threw an exception"), std::string::npos) << e.what();
  }
  try {
    host.CreateSegmenter("org.ccgs.test.segmenter", {{"levles", "3"}});
    FAIL() << "expected an unknown-option error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown option 'levles' (known options: levels)"), std::string::npos)
        << e.what();
  }
  try {
    host.CreateSegmenter("org.ccgs.test.segmenter", {{"levels", "100"}});
    FAIL() << "expected a range error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'levels' must be in [2, 64]"), std::string::npos) << e.what();
  }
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
