

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/dataset.h"
#include "framework/io/image_io.h"
#include "framework/render/field_render.h"
#include "framework/report/html.h"
#include "framework/report/progress_log.h"
#include "framework/report/run_report.h"
#include "framework/scene/field_ply.h"
#include "framework/scene/scene_graph.h"
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace ccgs::report {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* kStyle = R"(
body { font: 14px/1.4 system-ui, sans-serif; margin: 24px auto; max-width: 1100px; color: #222; padding: 0 16px; }
h1 { font-size: 22px; } h2 { font-size: 17px; margin-top: 28px; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 8px 0; } td, th { padding: 3px 10px; border-bottom: 1px solid #eee; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.plots { display: flex; flex-wrap: wrap; gap: 12px; }
.views { display: grid; grid-template-columns: repeat(3, 1fr); gap: 6px; align-items: start; }
.views img, .overlay img { width: 100%; display: block; image-rendering: pixelated; }
.overlay { position: relative; } .overlay img + img { position: absolute; left: 0; top: 0; opacity: 0.5; }
figure { margin: 0; } figcaption { font-size: 12px; color: #555; }
.objects { display: flex; flex-wrap: wrap; gap: 8px; } .objects figure { width: 128px; }
.swatch { display: inline-block; width: 10px; height: 10px; border-radius: 2px; margin-right: 4px; }
.masks { display: flex; gap: 6px; flex-wrap: wrap; } .masks img { width: 200px; image-rendering: pixelated; }
dl dt { font-weight: bold; margin-top: 6px; } dl dd { margin-left: 16px; color: #444; }
.note { color: #777; font-size: 12px; }
)";

// What each metric means, as framework/eval computes it (the CCGS paper's definitions).
const std::vector<std::tuple<std::string, std::string, std::string>>& MetricDefinitions() {
  static const std::vector<std::tuple<std::string, std::string, std::string>> defs = {
      {"psnr", "PSNR (dB)", "10·log10(1 / MSE) of the re-rendered held-out views against their images, colours in [0, 1]."},
      {"ssim", "SSIM", "Mean structural similarity, 11×11 Gaussian window (σ 1.5), as 3DGS computes it."},
      {"miou_s", "mIoU_s (%)", "Single-view mIoU: in each view, predicted masks matched one-to-one to the ground-truth masks (linear assignment); mean IoU of the ground-truth masks, averaged over views."},
      {"miou_m", "mIoU_m (%)", "Multi-view mIoU: one assignment of predicted ids to ground-truth ids over the whole sequence, IoU summed over views; an id that changes between views is penalised."},
      {"miou_3d", "mIoU_3D (%)", "3D mIoU over Gaussians: ground-truth labels carried onto Gaussian centres by nearest neighbour (none beyond γ), predicted labels matched one-to-one to classes."},
      {"chamfer", "Chamfer", "Symmetric Chamfer distance between Gaussian centres and the ground-truth point cloud (mean of the two directions, scene units)."},
  };
  return defs;
}

std::string Num(double v, int precision = 4) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

// The summary's stages (an empty list when it has none); a reference into `summary`, so pointers
// to its elements stay valid.
const json& Stages(const json& summary) {
  static const json none = json::array();
  const auto it = summary.find("stages");
  return it != summary.end() && it->is_array() ? *it : none;
}


// The figure `key` of the last stage named `stage` that has it; NaN when none has.
double Figure(const json& summary, const std::string& stage, const std::string& key) {
  double value = NAN;
  for (const auto& s : Stages(summary)) {
    if (s.value("stage", "") != stage || !s.contains("figures") || !s["figures"].contains(key)) continue;
    if (s["figures"][key].is_number()) value = s["figures"][key].get<double>();
  }
  return value;
}

std::string SummarySection(const json& summary) {
  std::ostringstream h;
  h << "<h2 id=\"summary\">Summary</h2><table><tr><th>stage</th><th>plugin</th><th>seconds</th><th>result</th></tr>";
  for (const auto& s : Stages(summary)) {
    h << "<tr><td>" << Escape(s.value("stage", "")) << "</td><td>" << Escape(s.value("plugin", "")) << "</td><td class=\"num\">"
      << Num(s.value("seconds", 0.0), 3) << "</td><td>" << Escape(s.value("brief", "")) << "</td></tr>";
  }
  h << "</table>";
  if (summary.contains("total_seconds")) {
    h << "<p>Total " << Num(summary["total_seconds"].get<double>(), 3) << " s";
    if (summary.contains("peak_memory_bytes")) h << ", peak memory " << Num(summary["peak_memory_bytes"].get<double>() / 1048576.0, 4) << " MiB";
    if (summary.value("stopped_early", false)) h << " — <b>stopped early</b>: the outputs hold what was done so far";
    h << ".</p>";
  }
  return h.str();
}

std::string TrainingSection(const fs::path& dir) {
  const auto events = ReadProgressLog(dir / "progress.jsonl");
  std::map<std::string, Series> losses;
  Series gaussians{"Gaussians", {}, {}};
  for (const auto& e : events) {
    // The optimiser's iterations, or the lift stage's refinement (a run has one or the other).
    const std::string step = e.value("step", "");
    if (step != "optimise" && step != "refine") continue;
    const double x = e.value("done", 0.0);
    for (const auto& [name, value] : e["figures"].items()) {
      if (!value.is_number()) continue;
      if (name == "gaussians") {
        gaussians.x.push_back(x), gaussians.y.push_back(value.get<double>());
      } else {
        auto& s = losses[name];
        s.name = name;
        s.x.push_back(x), s.y.push_back(value.get<double>());
      }
    }
  }
  if (gaussians.x.empty() && losses.empty()) return "";
  std::vector<Series> loss_series;
  for (const char* order : {"loss", "l1", "l2d", "l3d", "plane"}) {
    if (losses.count(order)) loss_series.push_back(losses[order]), losses.erase(order);
  }
  for (auto& [name, s] : losses) loss_series.push_back(s);
  std::ostringstream h;
  h << "<h2 id=\"training\">Training</h2><div class=\"plots\">"
    << SvgLinePlot(loss_series, {"Loss per term", "iteration", "loss", true})
    << SvgLinePlot({gaussians}, {"Gaussian count", "iteration", "Gaussians", false}) << "</div>"
    << "<p class=\"note\">From progress.jsonl (" << events.size() << " reports): loss = total, l1 = image L1, "
    << "l2d / l3d = 2D / 3D identity cross-entropy, plane = piecewise-plane loss.</p>";
  return h.str();
}

// What an evaluate stage's figures were measured on: a field evaluation renders views (it has
// PSNR; `held_out` says whether the dataset held them out of training); a mask evaluation scores
// the association's masks on the training frames.
std::string MeasuredOn(const json& figures) {
  if (figures.contains("psnr")) {
    const double views = figures.value("views", 0.0);
    const bool held_out = figures.value("held_out", 0.0) > 0;
    return "field renders of " + Num(views) + (held_out ? " held-out" : "") + " view" + (views == 1 ? "" : "s");
  }
  return "association masks, training frames";
}

std::string MetricsSection(const json& summary) {
  // Every evaluate stage's scores, each in its own column that says what it measured (a demo's
  // first scores the association's masks on the training frames, its second the field's renders
  // of held-out views: the same metric name, two different figures).
  std::vector<std::pair<std::string, std::map<std::string, double>>> columns;
  for (const auto& s : Stages(summary)) {
    if (s.value("stage", "") != "evaluate" || !s.contains("figures")) continue;
    std::map<std::string, double> values;
    for (const auto& [k, v] : s["figures"].items()) if (v.is_number()) values[k] = v.get<double>();
    if (!values.empty()) columns.push_back({MeasuredOn(s["figures"]), values});
  }
  if (columns.empty()) return "";
  std::ostringstream h;
  h << "<h2 id=\"metrics\">Metrics</h2><table><tr><th>metric</th>";
  for (const auto& [on, values] : columns) h << "<th>measured on " << Escape(on) << "</th>";
  h << "<th>definition</th></tr>";
  for (const auto& [key, name, definition] : MetricDefinitions()) {
    bool any = false;
    for (const auto& [on, values] : columns) any = any || values.count(key);
    if (!any) continue;
    h << "<tr><td><a href=\"#def-" << key << "\">" << Escape(name) << "</a></td>";
    for (const auto& [on, values] : columns) {
      const auto it = values.find(key);
      h << "<td class=\"num\">" << (it == values.end() ? std::string("–") : Num(it->second)) << "</td>";
    }
    h << "<td>" << Escape(definition) << "</td></tr>";
  }
  h << "</table><dl>";
  for (const auto& [key, name, definition] : MetricDefinitions()) {
    h << "<dt id=\"def-" << key << "\">" << Escape(name) << "</dt><dd>" << Escape(definition) << "</dd>";
  }
  h << "</dl><p class=\"note\">Each column says what its figures were measured on: the association's masks over the "
       "training frames (what the optimiser learnt from), or the trained field's renders of held-out views (frames it "
       "never saw). Definitions follow Hu et al., <i>Pointmap Association and Piecewise-Plane Constraint "
       "for Consistent and Compact 3D Gaussian Segmentation Field</i>, as implemented in framework/eval.</p>";
  return h.str();
}

std::string AssociationSection(const json& summary) {
  const double evaluated = Figure(summary, "evaluate", "pred_objects");
  const double found = std::isnan(evaluated) ? Figure(summary, "associate", "objects") : evaluated;
  const double truth = Figure(summary, "evaluate", "gt_objects");
  const std::vector<std::pair<std::string, double>> figures = {
      {"ids found", found},
      {"ground-truth ids", truth},
      {"fragments joined", Figure(summary, "associate", "joined_fragments")},
      {"masks split", Figure(summary, "associate", "split_masks")},
      {"ids merged", Figure(summary, "associate", "merged_ids")}};
  std::vector<std::string> names;
  Series values{"count", {}, {}};
  for (const auto& [name, v] : figures) {
    if (std::isnan(v)) continue;
    names.push_back(name);
    values.y.push_back(v);
  }
  if (names.empty()) return "";
  std::ostringstream h;
  h << "<h2 id=\"association\">Association</h2>"
    << SvgBarChart(names, {values}, {"Object ids and how the associator reached them", "", "count", false, 640, 260});
  if (!std::isnan(found) && !std::isnan(truth)) {
    h << "<p>" << Num(found) << " object ids for " << Num(truth) << " ground-truth objects";
    if (found > truth) h << " (" << Num(found - truth) << " fragments never joined)";
    h << ".</p>";
  }
  return h.str();
}

std::string ViewsSection(const fs::path& dir, const json& summary, int max_views) {
  const fs::path renders = dir / "renders";
  if (!fs::is_directory(renders)) return "";
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(renders)) {
    const std::string file = entry.path().filename().string();
    if (file.size() > 8 && file.ends_with("_rgb.png")) names.push_back(file.substr(0, file.size() - 8));
  }
  std::sort(names.begin(), names.end());
  if (names.empty()) return "";
  // Ground truth from the dataset the run read, by frame name.
  std::map<std::string, fs::path> truth;
  const std::string dataset = summary.value("dataset", "");
  if (!dataset.empty()) {
    try {
      io::DatasetOptions options;
      options.path = dataset;
      const auto d = io::OpenDataset(options);
      for (int i = 0; i < d->size(); ++i) truth[d->FilesAt(i).name] = d->FilesAt(i).rgb;
    } catch (const Error& e) {
      CCGS_WARN("report: no ground-truth images (" << e.what() << ")");
    }
  }
  std::ostringstream h;
  h << "<h2 id=\"views\">Held-out views</h2><div class=\"views\"><b>ground truth</b><b>render</b><b>segmentation over the render</b>";
  int shown = 0;
  // Spread the shown views over the sequence.
  const std::size_t count = std::min(names.size(), static_cast<std::size_t>(std::max(max_views, 1)));
  for (std::size_t i = 0; i < count; ++i) {
    const std::string& name = names[i * names.size() / count];
    const fs::path rgb = renders / (name + "_rgb.png"), seg = renders / (name + "_segmentation.png");
    const auto gt = truth.find(name);
    h << "<figure>";
    if (gt != truth.end() && fs::is_regular_file(gt->second)) h << "<img alt=\"ground truth " << Escape(name) << "\" src=\"" << DataUri(gt->second) << "\">";
    else h << "<p class=\"note\">no ground-truth image</p>";
    h << "<figcaption>" << Escape(name) << "</figcaption></figure><figure><img alt=\"render " << Escape(name) << "\" src=\""
      << DataUri(rgb) << "\"></figure><figure class=\"overlay\"><img alt=\"render\" src=\"" << DataUri(rgb) << "\">";
    if (fs::is_regular_file(seg)) h << "<img alt=\"segmentation " << Escape(name) << "\" src=\"" << DataUri(seg) << "\">";
    h << "</figure>";
    ++shown;
  }
  h << "</div><p class=\"note\">" << shown << " of " << names.size() << " held-out views.</p>";
  return h.str();
}

// A camera looking at `box` along `forward` (a unit vector in field axes), far enough to see it all.
sdk::Camera ThumbnailCamera(const scene::Bounds& box, const std::array<double, 3>& forward, int width, int height) {
  const auto c = box.Center();
  double radius = 0;  // of the box's bounding sphere
  for (int a = 0; a < 3; ++a) radius += 0.25 * (box.max[a] - box.min[a]) * (box.max[a] - box.min[a]);
  radius = std::max(std::sqrt(radius), 1e-3);
  const double fov = 50.0 * M_PI / 180.0, distance = radius / std::tan(0.5 * fov) * 1.05;
  sdk::Camera camera;
  camera.width = width, camera.height = height;
  camera.fy = camera.fx = 0.5 * height / std::tan(0.5 * fov);
  camera.cx = 0.5 * (width - 1), camera.cy = 0.5 * (height - 1);
  // Camera axes (OpenCV): z = forward, x = right, y = down; "up" in the field is taken as the
  // dataset camera's -y when given, else -y.
  std::array<double, 3> z = forward, down = {0, 1, 0};
  if (std::fabs(z[1]) > 0.95) down = {0, 0, 1};
  std::array<double, 3> x = {down[1] * z[2] - down[2] * z[1], down[2] * z[0] - down[0] * z[2], down[0] * z[1] - down[1] * z[0]};
  const double xn = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  for (auto& v : x) v /= xn;
  const std::array<double, 3> y = {z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]};
  camera.cam_to_world = {x[0], y[0], z[0], c[0] - z[0] * distance, x[1], y[1], z[1], c[1] - z[1] * distance,
                         x[2], y[2], z[2], c[2] - z[2] * distance, 0, 0, 0, 1};
  return camera;
}

std::string ObjectsSection(const fs::path& dir, const json& summary, const RunReportOptions& options) {
  const fs::path field_path = options.field.empty() ? dir / "field.ply" : options.field;
  if (!fs::is_regular_file(field_path)) return "";
  scene::FieldMetadata metadata;
  scene::SceneGraph graph(scene::ReadFieldPly(field_path, &metadata), metadata.class_names);
  scene::ApplyMetadata(graph, metadata);
  // Look the way the dataset's first camera looks, so thumbnails show objects from a familiar side.
  std::array<double, 3> forward = {0, 0, 1};
  const std::string dataset = summary.value("dataset", "");
  if (!dataset.empty()) {
    try {
      io::DatasetOptions o;
      o.path = dataset;
      const auto m = io::OpenDataset(o)->CameraAt(0).cam_to_world;
      forward = {m[2], m[6], m[10]};
    } catch (const Error&) {
    }
  }
  std::vector<const scene::ObjectNode*> nodes;
  for (const auto& node : graph.objects()) nodes.push_back(&node);
  std::stable_sort(nodes.begin(), nodes.end(), [](auto* a, auto* b) { return a->count() > b->count(); });
  if (nodes.size() > static_cast<std::size_t>(options.max_objects)) nodes.resize(options.max_objects);
  std::ostringstream h;
  h << "<h2 id=\"objects\">Objects</h2><p>" << graph.objects().size() << " objects, " << graph.field().size()
    << " Gaussians (" << graph.unlabelled().count() << " unlabelled)";
  if (nodes.size() < graph.objects().size()) h << "; the " << nodes.size() << " largest shown";
  h << ".</p><div class=\"objects\">";
  const fs::path scratch = core::TemporaryPathFor(dir / "report_thumbnail.png");
  for (const scene::ObjectNode* node : nodes) {
    const sdk::GaussianField object = graph.ExtractObject(node->id);
    sdk::Image<float> rgb;
    render::RenderField(object, ThumbnailCamera(node->bounds, forward, options.thumbnail_width, options.thumbnail_height), &rgb,
                      nullptr);
    sdk::ImageRgb8 image(rgb.width, rgb.height, 3);
    for (std::size_t p = 0; p < rgb.pixels.size(); ++p) image.pixels[p] = static_cast<std::uint8_t>(std::lround(rgb.pixels[p] * 255.f));
    io::WriteImagePng(scratch, image);
    const auto& color = node->color;
    h << "<figure><img alt=\"" << Escape(node->name) << "\" src=\"" << DataUri(scratch) << "\"><figcaption><span class=\"swatch\" "
      << "style=\"background: rgb(" << int(color[0]) << "," << int(color[1]) << "," << int(color[2]) << ")\"></span>"
      << Escape(node->name) << " · " << node->count() << "</figcaption></figure>";
  }
  std::error_code ec;
  fs::remove(scratch, ec);
  h << "</div>";
  return h.str();
}

std::string MasksSection(const fs::path& dir) {
  const fs::path previews = dir / "masks" / "preview";
  if (!fs::is_directory(previews)) return "";
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(previews)) if (entry.path().extension() == ".png") files.push_back(entry.path());
  if (files.empty()) return "";
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    // Frame names end in a number (rgb_12): order by it, not by text.
    auto number = [](const fs::path& p) {
      const std::string s = p.stem().string();
      const auto digits = s.find_last_not_of("0123456789");
      return s.size() > digits + 1 ? std::stol(s.substr(digits + 1)) : 0L;
    };
    return number(a) < number(b);
  });
  std::ostringstream h;
  h << "<h2 id=\"masks\">Consistent masks</h2><div class=\"masks\">";
  const std::size_t shown = std::min<std::size_t>(files.size(), 4);
  for (std::size_t i = 0; i < shown; ++i) {
    const fs::path& f = files[i * files.size() / shown];
    h << "<figure><img alt=\"mask " << Escape(f.stem().string()) << "\" src=\"" << DataUri(f) << "\"><figcaption>"
      << Escape(f.stem().string()) << "</figcaption></figure>";
  }
  h << "</div><p class=\"note\">" << shown << " of " << files.size() << " frames; one colour per object id, the same in every frame.</p>";
  return h.str();
}

std::string AblationSection(const json& ablation) {
  if (!ablation.is_object() || !ablation.contains("rows") || ablation["rows"].empty()) return "";
  std::vector<std::string> rows;
  std::map<std::string, Series> metrics;
  for (const auto& r : ablation["rows"]) {
    rows.push_back(r.value("row", r.value("label", "")));
    for (const char* key : {"miou_3d", "miou_m", "miou_s", "psnr"}) {
      auto& s = metrics[key];
      s.name = key;
      s.y.push_back(r.contains(key) && r[key].is_number() ? r[key].get<double>() : NAN);
    }
  }
  std::ostringstream h;
  h << "<h2 id=\"ablation\">Ablation</h2>"
    << SvgBarChart(rows, {metrics["miou_3d"], metrics["miou_m"], metrics["miou_s"]}, {"Segmentation by ablation row", "", "%", false, 720, 300})
    << SvgBarChart(rows, {metrics["psnr"]}, {"Held-out PSNR by ablation row", "", "dB", false, 720, 260})
    << "<table><tr><th>row</th><th>configuration</th></tr>";
  for (const auto& r : ablation["rows"]) h << "<tr><td>" << Escape(r.value("row", "")) << "</td><td>" << Escape(r.value("label", "")) << "</td></tr>";
  h << "</table>";
  return h.str();
}

std::string ExportsSection(const fs::path& dir) {
  const fs::path index = dir / "export" / "objects.json";
  if (!fs::is_regular_file(index)) return "";
  json doc;
  try {
    doc = json::parse(std::ifstream(index));
  } catch (const json::exception&) {
    return "";
  }
  std::ostringstream h;
  h << "<h2 id=\"exports\">Exports</h2><p>";
  for (const auto& f : doc["scene"].value("files", json::array())) {
    const std::string path = "export/" + f.value("path", "");
    h << "<a href=\"" << Escape(path) << "\">" << Escape(f.value("format", "") + ": " + path) << "</a><br>";
  }
  std::size_t per_object = 0;
  for (const auto& o : doc.value("objects", json::array())) per_object += o.value("files", json::array()).size();
  h << per_object << " per-object files, listed in <a href=\"export/objects.json\">export/objects.json</a>. "
    << "<code>ccgs view</code> on this folder shows the field interactively.</p>";
  return h.str();
}

}  // namespace

fs::path WriteReport(const fs::path& dir, const json& summary, const RunReportOptions& options) {
  const std::string title = options.title.empty() ? "ccgs report — " + fs::absolute(dir).lexically_normal().filename().string()
                                                  : options.title;
  std::ostringstream page;
  page << "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << Escape(title)
       << "</title><style>" << kStyle << "</style></head><body><h1>" << Escape(title) << "</h1>";
  if (summary.contains("config")) page << "<p class=\"note\">config " << Escape(summary.value("config", "")) << " · dataset " << Escape(summary.value("dataset", "")) << "</p>";
  page << SummarySection(summary) << MetricsSection(summary) << TrainingSection(dir) << AssociationSection(summary)
       << ViewsSection(dir, summary, options.max_views) << ObjectsSection(dir, summary, options) << MasksSection(dir)
       << AblationSection(options.ablation) << ExportsSection(dir) << "</body></html>\n";
  const fs::path path = dir / "report.html";
  const std::string html = page.str();
  core::WriteStreamAtomically(path, [&](std::ostream& out) { out << html; }, false);
  return path;
}

fs::path WriteRunReport(const fs::path& result_dir, const RunReportOptions& options) {
  const fs::path summary_path = result_dir / "summary.json";
  CCGS_CHECK_INPUT(fs::is_regular_file(summary_path), result_dir.string() << ": no summary.json (is it the output folder of a run?)");
  json summary;
  try {
    summary = json::parse(std::ifstream(summary_path));
  } catch (const json::exception& e) {
    throw InputError(summary_path.string() + ": not valid JSON (" + e.what() + ")");
  }
  return WriteReport(result_dir, summary, options);
}

}  // namespace ccgs::report
