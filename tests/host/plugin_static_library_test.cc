// A plugin that links a library statically must keep calling its own copy even when the host
// process has loaded another copy of the same library (a host linking zlib, a plugin with its own
// static zlib). ccgs_add_plugin() links with -Wl,--exclude-libs,ALL, so the copy stays private; a
// plugin built without it exports the library's symbols, the host's copy takes its calls over,
// and the host warns when it loads it, naming the symbols.
#include <gtest/gtest.h>

#include <string>

#include "framework/plugin/plugin_host.h"

extern "C" int ccgs_test_codec_version();

namespace {
using namespace ccgs;
using plugin::Diagnostic;
using plugin::PluginHost;

sdk::label_t CodecVersionSeenBy(const PluginHost& host, const std::string& id) {
  sdk::Frame frame;
  frame.rgb = sdk::ImageRgb8(4, 3, 3);
  sdk::MaskSet masks;
  const sdk::Status status = host.CreateSegmenter(id)->Segment(frame, &masks);
  EXPECT_TRUE(status.ok()) << status.message();
  return masks.labels.pixels.empty() ? 0 : masks.labels.pixels.front();
}

TEST(PluginStaticLibrary, APluginBuiltWithCcgsAddPluginCallsItsOwnCopyAndLoadsWithoutWarning) {
  ASSERT_EQ(ccgs_test_codec_version(), 1);  // the host's shared copy is loaded and global
  PluginHost host;
  host.ScanFolders({CCGS_TEST_CODEC_SEALED_PLUGINS});
  ASSERT_NE(host.Find("org.ccgs.test.codec_sealed"), nullptr);
  EXPECT_TRUE(host.diagnostics().empty()) << host.diagnostics().front().message;
  EXPECT_EQ(CodecVersionSeenBy(host, "org.ccgs.test.codec_sealed"), 2);
}

TEST(PluginStaticLibrary, APluginExportingItsStaticLibraryIsLoadedWithAWarningNamingTheSymbols) {
  ASSERT_EQ(ccgs_test_codec_version(), 1);
  PluginHost host;
  host.ScanFolders({CCGS_TEST_CODEC_LEAKY_PLUGINS});
  ASSERT_NE(host.Find("org.ccgs.test.codec_leaky"), nullptr);
  ASSERT_EQ(host.diagnostics().size(), 1u);
  const Diagnostic& d = host.diagnostics().front();
  EXPECT_EQ(d.level, Diagnostic::Level::kWarning);
  EXPECT_EQ(d.plugin_id, "org.ccgs.test.codec_leaky");
  EXPECT_NE(d.message.find("(org.ccgs.test.codec_leaky): exports 1 symbol outside the SDK (ccgs_test_codec_version)"),
            std::string::npos)
      << d.message;
  EXPECT_NE(d.message.find("build the plugin with ccgs_add_plugin()"), std::string::npos) << d.message;
  // What the warning is about: the host's copy answered the plugin's call.
  EXPECT_EQ(CodecVersionSeenBy(host, "org.ccgs.test.codec_leaky"), 1);
}

}  // namespace
