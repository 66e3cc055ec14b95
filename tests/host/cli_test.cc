// Drives the `ccgs` executable as a user would and checks exit codes and output.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "ccgs/sdk/version.h"
#include "tests/support/run_command.h"

namespace {
namespace fs = std::filesystem;

using Outcome = ccgs::test_support::CommandOutcome;

Outcome RunTool(const std::string& arguments) {
  return ccgs::test_support::RunCommand(std::string(CCGS_TOOL) + " " + arguments);
}

}  // namespace

TEST(CcgsTool, VersionReportsAbiApiAbiFactsAndCuda) {
  const Outcome o = RunTool("--version --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const auto j = nlohmann::json::parse(o.out);
  EXPECT_EQ(j["abi_version"], CCGS_SDK_ABI_VERSION);
  EXPECT_EQ(j["api_version"], CCGS_SDK_API_VERSION);
  EXPECT_EQ(j["abi"], "libstdc++/cxx11, itanium");
  EXPECT_EQ(j["compiler"], CCGS_SDK_COMPILER);
#if defined(CCGS_HAVE_CUDA)
  EXPECT_TRUE(j["cuda_compiled_in"].get<bool>());
#else
  EXPECT_FALSE(j["cuda_compiled_in"].get<bool>());
#endif
  const Outcome text = RunTool("--version");
  EXPECT_NE(text.out.find("ABI version " + std::to_string(CCGS_SDK_ABI_VERSION)), std::string::npos) << text.out;
}

TEST(CcgsTool, PluginsJsonListsPluginsAndReportsRefusalsWithoutStopping) {
  const Outcome o = RunTool(std::string("plugins --json --plugin-dir ") + CCGS_TEST_BAD_PLUGINS +
                            " --plugin-dir " + CCGS_TEST_GOOD_PLUGINS);
  // Every plugin is listed, and the refusals make the exit status 1.
  ASSERT_EQ(o.exit_code, 1) << o.err;
  const auto j = nlohmann::json::parse(o.out);
  bool found_segmenter = false;
  for (const auto& p : j["plugins"]) {
    EXPECT_TRUE(p.contains("kind") && p.contains("version") && p.contains("abi_version") && p.contains("api_version"));
    if (p["id"] == "org.ccgs.test.segmenter") {
      found_segmenter = true;
      EXPECT_EQ(p["kind"], "segmenter");
      EXPECT_EQ(p["version"], "1.0.0");
      EXPECT_EQ(p["abi_version"], CCGS_SDK_ABI_VERSION);
      EXPECT_EQ(p["abi"], "libstdc++/cxx11, itanium");
      const nlohmann::json expected = nlohmann::json::parse(R"([{"key": "levels", "type": "int64", "required": false,
          "help": "number of brightness bands", "default": "4", "min": 2, "max": 64, "range": "[2, 64]"}])");
      EXPECT_EQ(p["options"], expected) << p["options"].dump();
    }
    if (p["id"] == "org.ccgs.test.optimizer") {
      ASSERT_EQ(p["options"].size(), 3u);
      EXPECT_EQ(p["options"][1], nlohmann::json::parse(R"({"key": "scale", "type": "double", "required": false,
          "help": "Gaussian scale", "default": "0.01", "above": 0.0, "range": "> 0"})"));
      EXPECT_EQ(p["options"][2]["type"], "list of double");
      EXPECT_EQ(p["options"][2]["default"], "[]");
    }
    if (p["id"] == "org.ccgs.test.needs_model") {
      EXPECT_EQ(p["options"][0], nlohmann::json::parse(R"({"key": "model", "type": "string", "required": true,
          "help": "weights file"})"));
    }
  }
  EXPECT_TRUE(found_segmenter);
  int refused = 0;
  for (const auto& d : j["problems"]) refused += d["level"] == "refused";
  EXPECT_EQ(refused, 3);  // ABI, standard library, newer API
  EXPECT_NE(o.err.find("libccgs_test_other_abi.so: refused: built for ABI version"),
            std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find("warning: " + std::string(CCGS_TEST_BAD_PLUGINS) + "/libnot_a_library.so: not a loadable library"),
            std::string::npos)
      << o.err;
  // Only the good plugins: nothing refused, exit 0.
  EXPECT_EQ(RunTool(std::string("plugins --plugin-dir ") + CCGS_TEST_GOOD_PLUGINS).exit_code, 0);
  const Outcome text = RunTool(std::string("plugins --plugin-dir ") + CCGS_TEST_BAD_PLUGINS);
  EXPECT_EQ(text.exit_code, 1);
  EXPECT_NE(text.err.find("error: 3 plugins were refused (see above)\n"), std::string::npos) << text.err;
}

TEST(CcgsTool, ARunNamesARefusedPluginAsRefusedAndAMisspeltOneWithASuggestion) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_cli_refused_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_EQ(RunTool("generate --quiet --frames 2 --size 32x24 --out " + (dir / "scene").string()).exit_code, 0);
  std::ofstream(dir / "s.yaml") << "dataset: " << (dir / "scene").string() << "\noutput: " << (dir / "out").string()
                                << "\nsegmenter: {plugin: org.ccgs.test.other_stdlib}\n";
  const Outcome refused = RunTool("--plugin-dir " + std::string(CCGS_TEST_BAD_PLUGINS) + " run --quiet " +
                                  (dir / "s.yaml").string());
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("'segmenter.plugin' 'org.ccgs.test.other_stdlib' was refused (see above)"), std::string::npos)
      << refused.err;
  EXPECT_EQ(refused.err.find("was not found"), std::string::npos) << refused.err;
  std::ofstream(dir / "s.yaml") << "dataset: " << (dir / "scene").string() << "\noutput: " << (dir / "out").string()
                                << "\nsegmenter: {plugin: org.ccgs.segmenter.rgdb}\n";
  const Outcome misspelt = RunTool("run --quiet " + (dir / "s.yaml").string());
  EXPECT_EQ(misspelt.exit_code, 1);
  EXPECT_NE(misspelt.err.find("'org.ccgs.segmenter.rgdb' was not found; did you mean 'org.ccgs.segmenter.rgbd'?"),
            std::string::npos)
      << misspelt.err;
  fs::remove_all(dir);
}

TEST(CcgsTool, UsageErrorsExitWithTwo) {
  EXPECT_EQ(RunTool("no-such-command").exit_code, 2);
  EXPECT_EQ(RunTool("plugins --no-such-flag").exit_code, 2);
  EXPECT_EQ(RunTool("--help").exit_code, 0);
  EXPECT_EQ(RunTool("plugins --help").exit_code, 0);
}
