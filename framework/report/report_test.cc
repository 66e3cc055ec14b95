#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <regex>

#include "framework/core/check.h"
#include "framework/report/html.h"
#include "framework/report/progress_log.h"
#include "framework/report/run_report.h"
#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/field_ply.h"

namespace ccgs::report {
namespace {
namespace fs = std::filesystem;

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

TEST(Html, EscapesAndInlinesBytesAsBase64) {
  EXPECT_EQ(Escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
  const fs::path file = fs::temp_directory_path() / ("ccgs_report_bytes_" + std::to_string(::getpid()) + ".png");
  std::ofstream(file, std::ios::binary) << "Man is";
  EXPECT_EQ(DataUri(file), "data:image/png;base64,TWFuIGlz");
  std::ofstream(file, std::ios::binary) << "Ma";
  EXPECT_EQ(DataUri(file), "data:image/png;base64,TWE=");
  fs::remove(file);
  EXPECT_THROW(DataUri(file), Error);
}

TEST(Html, TicksAreRoundAndCoverTheRange) {
  EXPECT_EQ(NiceTicks(0, 1, 5), (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1}));
  EXPECT_EQ(NiceTicks(3, 97, 5), (std::vector<double>{20, 40, 60, 80}));
  const auto t = NiceTicks(0, 3000, 6);
  EXPECT_EQ(t.front(), 0);
  EXPECT_EQ(t.back(), 3000);
  EXPECT_EQ(t.size(), 7u);
}

TEST(Html, LinePlotDrawsEveryPointAndLeavesNonPositiveOutOnALogAxis) {
  const Series a{"loss", {0, 100, 200, 300}, {1.0, 0.5, 0.25, 0.0}};
  const std::string svg = SvgLinePlot({a}, {"Loss", "iteration", "loss", true});
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(Count(svg, "<polyline"), 1u);
  const std::smatch m = [&] {
    std::smatch r;
    std::regex_search(svg, r, std::regex("points=\"([^\"]*)\""));
    return r;
  }();
  EXPECT_EQ(Count(m[1].str(), ","), 3u);  // the zero is not drawn on a log axis
  EXPECT_NE(svg.find(">loss</text>"), std::string::npos);
  const std::string bars = SvgBarChart({"found", "truth"}, {{"count", {}, {12, 9}}}, {"Ids", "", "count"});
  EXPECT_EQ(Count(bars, "<rect x="), 2u + 1u + 1u);  // two bars, the frame, the legend swatch
}

TEST(ProgressLog, KeepsEveryReportWithFiguresAndSkipsATornLine) {
  const fs::path file = fs::temp_directory_path() / ("ccgs_progress_" + std::to_string(::getpid()) + ".jsonl");
  {
    ProgressLog log(file);
    log.Append({"optimise", 100, 300, {{"loss", 0.5}, {"gaussians", 1000}}});
    log.Append({"segment", 3, 8, {}});
    log.Append({"optimise", 200, 300, {{"loss", 0.25}, {"gaussians", 1200}}});
  }
  std::ofstream(file, std::ios::app) << "{\"step\": \"optimise\", \"do";  // being written
  const auto lines = ReadProgressLog(file);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[1]["done"], 200);
  EXPECT_EQ(lines[1]["figures"]["gaussians"], 1200);
  fs::remove(file);
  EXPECT_TRUE(ReadProgressLog(file).empty());
}

TEST(RunReport, OneSelfContainedPageFromTheResultFolder) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_report_run_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  EXPECT_THROW(WriteRunReport(dir), InputError);
  const nlohmann::json summary = {
      {"config", "scene.yaml"},
      {"dataset", ""},
      {"total_seconds", 12.5},
      {"stages",
       {{{"stage", "associate"}, {"plugin", "org.ccgs.associator.pointmap"}, {"seconds", 1.0}, {"brief", "9 objects"},
         {"figures", {{"objects", 9}, {"joined_fragments", 4}, {"split_masks", 2}, {"merged_ids", 1}}}},
        {{"stage", "evaluate"}, {"plugin", ""}, {"seconds", 1.0}, {"brief", "masks"},
         {"figures", {{"miou_s", 64.5}, {"miou_m", 62.75}, {"pred_objects", 9}, {"gt_objects", 7}}}},
        {{"stage", "evaluate"}, {"plugin", ""}, {"seconds", 2.0}, {"brief", "field"},
         {"figures", {{"psnr", 27.5}, {"miou_m", 71.25}, {"views", 15}, {"held_out", 1}, {"pred_objects", 9}, {"gt_objects", 7}}}}}}};
  std::ofstream(dir / "summary.json") << summary.dump();
  {
    ProgressLog log(dir / "progress.jsonl");
    for (int i = 1; i <= 5; ++i) log.Append({"optimise", i * 100, 500, {{"loss", 1.0 / i}, {"l1", 0.5 / i}, {"gaussians", 1000.0 + i}}});
  }
  scene::RandomFieldOptions o;
  o.gaussians = 300;
  o.objects = 3;
  scene::WriteFieldPly(dir / "field.ply", scene::RandomField(o));

  const fs::path written = WriteRunReport(dir);
  EXPECT_EQ(written, dir / "report.html");
  std::ifstream in(written);
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* section : {"id=\"summary\"", "id=\"metrics\"", "id=\"training\"", "id=\"association\"", "id=\"objects\""}) {
    EXPECT_NE(html.find(section), std::string::npos) << section;
  }
  EXPECT_EQ(html.find("id=\"views\""), std::string::npos);  // no renders/ folder
  EXPECT_EQ(Count(html, "<img "), 3u);                      // one thumbnail per object
  EXPECT_EQ(Count(html, "src=\"data:image/png;base64,"), 3u);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(Count(html, "<svg"), 3u);  // losses, Gaussian count, association
  EXPECT_NE(html.find("9 object ids for 7 ground-truth objects (2 fragments never joined)"), std::string::npos);
  // One column per evaluation, saying what it measured: the same metric, two figures.
  EXPECT_NE(html.find("<th>measured on association masks, training frames</th><th>measured on field renders of 15 "
                      "held-out views</th>"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"num\">62.75</td><td class=\"num\">71.25</td>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"num\">64.5</td><td class=\"num\">–</td>"), std::string::npos);
  fs::remove_all(dir);
}

TEST(RunReport, AblationRowsBecomeCharts) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_report_ablate_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  RunReportOptions options;
  options.title = "ablation";
  options.ablation = {{"rows",
                       {{{"row", "baseline"}, {"label", "baseline (video2d assoc.)"}, {"miou_3d", 40.5}, {"psnr", 25.0}},
                        {{"row", "pointmap"}, {"label", "+pointmap association"}, {"miou_3d", 61.25}, {"psnr", 25.5}}}}};
  WriteReport(dir, {{"stages", nlohmann::json::array()}}, options);
  std::ifstream in(dir / "report.html");
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(html.find("<title>ablation</title>"), std::string::npos);
  EXPECT_NE(html.find("id=\"ablation\""), std::string::npos);
  EXPECT_EQ(Count(html, "<svg"), 2u);  // segmentation scores, PSNR
  EXPECT_NE(html.find("pointmap, miou_3d: 61.25"), std::string::npos);
  EXPECT_NE(html.find("+pointmap association"), std::string::npos);
  // Category labels wrap within their group's width instead of running into the next one.
  const std::string long_labels = SvgBarChart({"ids found", "ground-truth ids", "fragments joined", "masks split", "ids merged"},
                                              {{"count", {}, {10, 9, 4, 2, 1}}}, {"t", "", "count", false, 400, 260});
  EXPECT_EQ(Count(long_labels, "class=\"category\""), 5u);
  EXPECT_NE(long_labels.find("<tspan x=\"" ), std::string::npos);
  EXPECT_NE(long_labels.find(">fragments</tspan>"), std::string::npos) << long_labels;
  EXPECT_EQ(html.find("id=\"objects\""), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::report
