// `ccgs eval masks PRED GT [--json]`: scores predicted instance masks against ground truth with
// mIoU_s (per view) and mIoU_m (multi-view: ids must stay consistent across views). PRED and GT are
// folders of single-channel id PNGs (GT may also be a dataset folder with semantic_instance/).
// Files pair up by the integer at the end of their names (rgb_12.png with semantic_instance_12.png),
// or by sorted order when names carry no number; predictions at another size are resized (nearest).
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "framework/cli/command.h"
#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/eval/mask_metrics.h"
#include "framework/io/image_io.h"

namespace ccgs::cli {
namespace {

namespace fs = std::filesystem;

struct EvalMasksArgs {
  std::string predicted, ground_truth;
  bool json = false;
};

// The trailing integer of a file stem, or -1.
long long TrailingNumber(const std::string& stem) {
  std::size_t end = stem.size(), begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  if (begin == end || end - begin > 15) return -1;
  return std::stoll(stem.substr(begin));
}

std::vector<fs::path> LabelFiles(fs::path dir, const char* what) {
  CCGS_CHECK_INPUT(fs::is_directory(dir), what << " '" << dir.string() << "' is not a folder");
  if (fs::is_directory(dir / "semantic_instance")) dir /= "semantic_instance";
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".png") files.push_back(entry.path());
  }
  CCGS_CHECK_INPUT(!files.empty(), what << " '" << dir.string() << "' holds no .png files");
  std::sort(files.begin(), files.end());
  return files;
}

// Pairs files by trailing number when every name has a distinct one, else by sorted order.
std::vector<std::pair<fs::path, fs::path>> Pair(const std::vector<fs::path>& pred, const std::vector<fs::path>& gt) {
  auto numbered = [](const std::vector<fs::path>& files, std::map<long long, fs::path>* out) {
    for (const auto& f : files) {
      const long long n = TrailingNumber(f.stem().string());
      if (n < 0 || !out->emplace(n, f).second) return false;
    }
    return true;
  };
  std::map<long long, fs::path> pn, gn;
  std::vector<std::pair<fs::path, fs::path>> pairs;
  if (numbered(pred, &pn) && numbered(gt, &gn)) {
    for (const auto& [n, p] : pn) {
      const auto it = gn.find(n);
      CCGS_CHECK_INPUT(it != gn.end(), p.string() << ": no ground-truth file numbered " << n);
      pairs.emplace_back(p, it->second);
    }
    return pairs;
  }
  CCGS_CHECK_INPUT(pred.size() == gt.size(), pred.size() << " predicted and " << gt.size()
                                                         << " ground-truth files, and the names carry no frame numbers to pair them by");
  for (std::size_t i = 0; i < pred.size(); ++i) pairs.emplace_back(pred[i], gt[i]);
  return pairs;
}

CommandAction Setup(CLI::App& command, const GlobalOptions&) {
  auto args = std::make_shared<EvalMasksArgs>();
  command.add_option("predicted", args->predicted, "Folder of predicted id PNGs")->required();
  command.add_option("ground_truth", args->ground_truth, "Folder of ground-truth id PNGs (or a dataset folder)")->required();
  command.add_flag("--json", args->json, "Print the scores as JSON");
  return [args]() {
    const auto pairs = Pair(LabelFiles(args->predicted, "predicted masks"), LabelFiles(args->ground_truth, "ground truth"));
    eval::MaskMetricAccumulator accumulator;
    int resized = 0;
    for (const auto& [p, g] : pairs) {
      sdk::LabelImage pred = io::ReadLabelPng(p);
      const sdk::LabelImage gt = io::ReadLabelPng(g);
      if (pred.width != gt.width || pred.height != gt.height) {
        pred = io::ResizeLabels(pred, gt.width, gt.height);
        ++resized;
      }
      accumulator.AddView(pred, gt);
    }
    if (resized > 0) CCGS_WARN(resized << " predicted mask images were resized to the ground truth's size (nearest neighbour)");
    const eval::MaskScores s = accumulator.Finish();
    if (args->json) {
      nlohmann::json j = {{"miou_s", s.miou_s}, {"miou_m", s.miou_m}, {"views", s.views},
                          {"gt_objects", s.gt_objects}, {"pred_objects", s.pred_objects}};
      nlohmann::json per_view = nlohmann::json::array();
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        per_view.push_back({{"predicted", pairs[i].first.filename().string()},
                            {"ground_truth", pairs[i].second.filename().string()},
                            {"miou", s.per_view[i] < 0 ? nlohmann::json(nullptr) : nlohmann::json(s.per_view[i])}});
      }
      j["per_view"] = per_view;
      std::printf("%s\n", j.dump(2).c_str());
      return 0;
    }
    std::printf("views            %d\n", s.views);
    std::printf("mIoU_s           %.2f\n", 100 * s.miou_s);
    std::printf("mIoU_m           %.2f\n", 100 * s.miou_m);
    std::printf("mIoU_s - mIoU_m  %.2f points\n", 100 * (s.miou_s - s.miou_m));
    std::printf("objects          %d predicted, %d in the ground truth\n", s.pred_objects, s.gt_objects);
    return 0;
  };
}

}  // namespace
}  // namespace ccgs::cli

CCGS_REGISTER_COMMAND(eval_masks, "eval masks", "Score predicted instance masks against ground truth (mIoU_s, mIoU_m)",
                      ccgs::cli::Setup);
