#include "framework/viewer/viewer_scene.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>
#include <unistd.h>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/dataset.h"

namespace ccgs::viewer {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  CCGS_CHECK_INPUT(in, path.string() << ": cannot be opened");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(path.string() + ": not valid JSON (" + e.what() + ")");
  }
}

// The field a result folder holds: the trained field, else the segmented point cloud.
fs::path FieldInFolder(const fs::path& dir) {
  for (const char* name : {"field.ply", "segmented_cloud.ply"}) {
    if (fs::is_regular_file(dir / name)) return dir / name;
  }
  CCGS_CHECK_INPUT(false, dir.string() << ": holds neither field.ply nor segmented_cloud.ply (is it the output "
                                          "folder of `ccgs run`?)");
  return {};
}

// A step coprime with n close to n / golden ratio: position i serves Gaussian (i * step) mod n, a
// permutation that spreads every prefix over the whole field (fields are written in spatial or
// per-object runs, so a prefix in file order would show one corner first).
std::uint64_t ScatterStep(std::uint64_t n) {
  if (n < 3) return 1;
  std::uint64_t step = static_cast<std::uint64_t>(static_cast<double>(n) * 0.6180339887) | 1;
  while (std::gcd(step, n) != 1) step += 2;
  return step % n == 0 ? 1 : step;
}

}  // namespace

ViewerScene::ViewerScene(const ViewerSceneOptions& options)
    : chunk_size_(std::max<std::size_t>(options.chunk_size, 1)),
      first_chunk_size_(std::clamp<std::size_t>(options.first_chunk_size, 1, chunk_size_)) {
  const fs::path input = options.input;
  CCGS_CHECK_INPUT(fs::exists(input), input.string() << ": no such file or folder");
  fs::path summary_path;
  if (fs::is_directory(input)) {
    root_ = fs::canonical(input);
    field_path_ = FieldInFolder(root_);
    if (fs::is_regular_file(root_ / "summary.json")) summary_path = root_ / "summary.json";
  } else {
    field_path_ = fs::canonical(input);
    root_ = field_path_.parent_path();
    whole_folder_ = false;
    servable_ = {field_path_.filename().string(), scene::FieldSidecarPath(field_path_).filename().string()};
  }
  sdk::GaussianField field = scene::ReadFieldOrPointCloudPly(field_path_, options.point_scale, &metadata_);
  graph_.emplace(std::move(field), metadata_.class_names);
  scene::ApplyMetadata(*graph_, metadata_);
  if (options.up) graph_->set_up({*options.up, "option"});
  background_ = options.background;
  Reorder();

  save_path_ = options.save_path.empty() ? field_path_.parent_path() / (field_path_.stem().string() + "_edited.ply")
                                         : fs::absolute(options.save_path);
  // Save never replaces what is being viewed (the field or its sidecar).
  // (Named in messages as the user gave them.)
  const fs::path field_as_given = whole_folder_ ? fs::path(options.input) / field_path_.filename() : fs::path(options.input);
  scene::CheckFieldOutputApart(options.save_path.empty() ? save_path_ : fs::path(options.save_path), field_as_given,
                               "save file");

  // Viewpoints: the dataset the user names, else the one the run's summary names.
  dataset_path_ = options.dataset;
  if (dataset_path_.empty() && !summary_path.empty()) {
    const json summary = ReadJson(summary_path);
    if (summary.contains("dataset") && summary["dataset"].is_string()) dataset_path_ = summary["dataset"].get<std::string>();
  }
  if (!dataset_path_.empty()) {
    try {
      io::DatasetOptions dataset_options;
      dataset_options.path = dataset_path_.string();
      const auto dataset = io::OpenDataset(dataset_options);
      for (int i = 0; i < dataset->size(); ++i) {
        const sdk::Camera c = dataset->CameraAt(i);
        cameras_.push_back({{"name", dataset->FilesAt(i).name},
                            {"width", c.width},
                            {"height", c.height},
                            {"fx", c.fx},
                            {"fy", c.fy},
                            {"cx", c.cx},
                            {"cy", c.cy},
                            {"cam_to_world", c.cam_to_world}});
      }
    } catch (const Error& e) {
      // The field is still worth showing without viewpoints (the dataset may have moved).
      if (!options.dataset.empty()) throw;
      CCGS_LOG(kWarning, "view: no viewpoints: " << e.what());
    }
  }

  // Downloads: the files each objects.json under the folder lists (the run's export/ folder, or
  // folders written by `ccgs export`), as paths relative to root().
  std::vector<fs::path> indexes;
  std::error_code walk_error;
  for (auto it = fs::recursive_directory_iterator(root_, fs::directory_options::skip_permission_denied, walk_error);
       it != fs::recursive_directory_iterator(); it.increment(walk_error)) {
    if (walk_error) break;
    if (it.depth() >= (whole_folder_ ? 2 : 1)) it.disable_recursion_pending();
    if (it->is_regular_file() && it->path().filename() == "objects.json") indexes.push_back(it->path());
  }
  std::sort(indexes.begin(), indexes.end());
  for (const fs::path& index : indexes) {
    json doc;
    try {
      doc = ReadJson(index);
    } catch (const Error& e) {
      CCGS_LOG(kWarning, "view: skipping " << index.string() << ": " << e.what());
      continue;
    }
    auto add = [&](json& list, const json& files) {
      if (!files.is_array()) return;
      for (const auto& f : files) {
        if (!f.contains("path") || !f["path"].is_string()) continue;
        const fs::path file = (index.parent_path() / f["path"].get<std::string>()).lexically_normal();
        if (!fs::is_regular_file(file)) continue;
        const std::string relative = fs::relative(file, root_).generic_string();
        if (relative.rfind("..", 0) == 0) continue;  // an index pointing outside is not followed
        list.push_back({{"format", f.value("format", file.extension().string())}, {"path", relative}});
        if (!whole_folder_) servable_.push_back(relative);
      }
    };
    if (doc.contains("scene")) add(scene_files_, doc["scene"].value("files", json::array()));
    for (const auto& object : doc.value("objects", json::array())) {
      const std::string id = std::to_string(object.value("id", 0));
      if (!object_files_.contains(id)) object_files_[id] = json::array();
      add(object_files_[id], object.value("files", json::array()));
    }
  }
}

void ViewerScene::Reorder() {
  const std::uint64_t n = graph_->field().size();
  const std::uint64_t step = ScatterStep(n);
  order_.resize(n);
  for (std::uint64_t i = 0; i < n; ++i) order_[i] = static_cast<std::uint32_t>((i * step) % n);
  chunk_offsets_ = {0};
  for (std::size_t size = first_chunk_size_; chunk_offsets_.back() < n; size = std::min(chunk_size_, 2 * size)) {
    chunk_offsets_.push_back(std::min<std::size_t>(n, chunk_offsets_.back() + size));
  }
  // The first chunk is what the page waits for before anything shows: have it ready.
  first_chunk_ply_ = chunk_count_unlocked() > 0 ? EncodeChunkPly(0) : std::string();
  first_chunk_points_ = chunk_count_unlocked() > 0 ? EncodeChunkPoints(0) : std::string();
}

bool ViewerScene::MayServe(const fs::path& relative) const {
  if (whole_folder_) return true;
  const std::string path = relative.lexically_normal().generic_string();
  return std::find(servable_.begin(), servable_.end(), path) != servable_.end();
}

fs::path ViewerScene::ProgressPath() const {
  std::string prefix = ".";  // built in steps: GCC 12 warns (-Wrestrict) on the one-line concatenation
  prefix += root_.filename().string();
  prefix += ".staging-";
  fs::path newest;
  fs::file_time_type newest_time{};
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(root_.parent_path(), ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0 || !fs::is_regular_file(entry.path() / "progress.jsonl", ec)) continue;
    const auto time = fs::last_write_time(entry.path() / "progress.jsonl", ec);
    if (newest.empty() || time > newest_time) newest = entry.path() / "progress.jsonl", newest_time = time;
  }
  return newest.empty() ? root_ / "progress.jsonl" : newest;
}

std::size_t ViewerScene::chunk_count() const {
  std::lock_guard lock(mutex_);
  return chunk_count_unlocked();
}

int ViewerScene::version() const {
  std::lock_guard lock(mutex_);
  return version_;
}

std::vector<std::uint32_t> ViewerScene::ChunkIndices(std::size_t k) const {
  CCGS_CHECK_INPUT(k + 1 < chunk_offsets_.size(),
                   "chunk " << k << " does not exist (the field has " << chunk_offsets_.size() - 1 << " chunks)");
  return {order_.begin() + static_cast<std::ptrdiff_t>(chunk_offsets_[k]),
          order_.begin() + static_cast<std::ptrdiff_t>(chunk_offsets_[k + 1])};
}

std::string ViewerScene::ChunkPly(std::size_t k) const {
  std::lock_guard lock(mutex_);
  return k == 0 && chunk_count_unlocked() > 0 ? first_chunk_ply_ : EncodeChunkPly(k);
}

std::string ViewerScene::ChunkPoints(std::size_t k) const {
  std::lock_guard lock(mutex_);
  return k == 0 && chunk_count_unlocked() > 0 ? first_chunk_points_ : EncodeChunkPoints(k);
}

std::string ViewerScene::EncodeChunkPly(std::size_t k) const {
  const auto indices = ChunkIndices(k);
  // Encoded in memory: no file, so nothing for another user to plant or read in a shared folder.
  scene::FieldPlyOptions ply_options;
  ply_options.identity = false;
  ply_options.sidecar = false;
  std::ostringstream out(std::ios::binary);
  scene::WriteFieldPly(out, graph_->field(), ply_options, &indices);
  std::string bytes = std::move(out).str();
  CCGS_CHECK(!bytes.empty(), "chunk " << k << " could not be encoded");
  return bytes;
}

std::string ViewerScene::EncodeChunkPoints(std::size_t k) const {
  const auto indices = ChunkIndices(k);
  const sdk::GaussianField& field = graph_->field();
  std::string bytes(indices.size() * 20, '\0');
  char* out = bytes.data();
  for (const std::uint32_t i : indices) {
    float values[4] = {field.means[i * 3], field.means[i * 3 + 1], field.means[i * 3 + 2], 0.0f};
    // Below opacity 0.1 a Gaussian barely shows; picking it would select what the user cannot see.
    const float opacity = 1.0f / (1.0f + std::exp(-field.opacity_logits[i]));
    if (opacity >= 0.1f) {
      const float widest = std::max({field.log_scales[i * 3], field.log_scales[i * 3 + 1], field.log_scales[i * 3 + 2]});
      values[3] = 2.0f * std::exp(widest);
    }
    const std::int32_t label = field.labels[i];
    std::memcpy(out, values, 16);
    std::memcpy(out + 16, &label, 4);
    out += 20;
  }
  return bytes;
}

json ViewerScene::Describe() const {
  std::lock_guard lock(mutex_);
  json objects = json::array();
  for (const scene::ObjectNode& node : graph_->objects()) {
    const std::string id = std::to_string(node.id);
    objects.push_back({{"id", node.id},
                       {"name", node.name},
                       {"class", node.class_name.empty() ? json(nullptr) : json(node.class_name)},
                       {"color", node.color},
                       {"gaussians", node.count()},
                       {"bbox", {{"min", node.body.min}, {"max", node.body.max}}},
                       {"bbox_all", {{"min", node.bounds.min}, {"max", node.bounds.max}}},
                       {"files", object_files_.contains(id) ? object_files_[id] : json::array()}});
  }
  const std::size_t n = order_.size();
  return {{"field", fs::relative(field_path_, root_).generic_string()},
          {"version", version_},
          {"gaussians", n},
          {"unlabelled_gaussians", graph_->unlabelled().count()},
          {"sh_degree", graph_->field().sh_degree},
          {"chunk_size", chunk_size_},
          {"chunks", chunk_offsets_.size() - 1},
          {"objects", objects},
          {"scene_files", scene_files_},
          {"cameras", cameras_},
          {"dataset", dataset_path_.string()},
          {"save_path", save_path_.string()},
          {"up", {{"axis", graph_->up().Name()}, {"vector", graph_->up().up}, {"source", graph_->up().source}}},
          {"background", background_}};
}

// The object-list edits (clean, merge, split, rename), in that order, before remove and move; every
// request is checked before anything changes.
void ViewerScene::ObjectEdits(const json& request, json& done) {
  const auto id_of = [&](const json& v, const char* what) {
    CCGS_CHECK_INPUT(v.is_number_integer(), "edit: " << what << " " << v.dump() << " is not an integer");
    graph_->Object(v.get<sdk::label_t>());
    return v.get<sdk::label_t>();
  };
  const json merges = request.value("merge", json::array()), splits = request.value("split", json::array()),
             renames = request.value("rename", json::array());
  for (const auto& m : merges) {
    CCGS_CHECK_INPUT(m.is_object() && m.contains("id") && m.contains("merged"),
                     "edit: a merge is {\"id\": KEPT, \"merged\": ID}, got " << m.dump());
    CCGS_CHECK_INPUT(id_of(m["id"], "object id") != id_of(m["merged"], "object id"), "edit: an object cannot be merged with itself");
  }
  for (const auto& id : splits) id_of(id, "object id");
  for (const auto& r : renames) {
    CCGS_CHECK_INPUT(r.is_object() && r.contains("id") && r.contains("name") && r["name"].is_string(),
                     "edit: a rename is {\"id\": ID, \"name\": NAME}, got " << r.dump());
    scene::CheckObjectName(id_of(r["id"], "object id"), r["name"].get<std::string>());
  }
  if (request.value("clean", false)) {
    const scene::CleanSummary summary = graph_->CleanObjects();
    json objects = json::array();
    for (const auto& o : summary.objects) {
      if (o.moved > 0) objects.push_back({{"id", o.id}, {"moved", o.moved}, {"gaussians", o.gaussians}});
    }
    done.push_back({{"edit", "clean"}, {"moved", summary.moved}, {"objects", objects}});
  }
  for (const auto& m : merges) {
    const auto kept = m["id"].get<sdk::label_t>(), merged = m["merged"].get<sdk::label_t>();
    if (!graph_->Find(kept) || !graph_->Find(merged)) continue;  // an earlier merge took one
    done.push_back({{"edit", "merge"}, {"id", kept}, {"merged", merged}, {"gaussians", graph_->MergeObjects(kept, merged)}});
  }
  for (const auto& v : splits) {
    const auto id = v.get<sdk::label_t>();
    if (!graph_->Find(id)) continue;
    json parts = json::array();
    for (const sdk::label_t part : graph_->SplitObject(id)) parts.push_back({{"id", part}, {"gaussians", graph_->Object(part).count()}});
    done.push_back({{"edit", "split"}, {"id", id}, {"new", parts}});
  }
  for (const auto& r : renames) {
    const auto id = r["id"].get<sdk::label_t>();
    if (!graph_->Find(id)) continue;
    graph_->RenameObject(id, r["name"].get<std::string>());
    done.push_back({{"edit", "rename"}, {"id", id}, {"name", r["name"]}});
  }
}

json ViewerScene::Edit(const json& request) {
  std::lock_guard lock(mutex_);
  CCGS_CHECK_INPUT(request.is_object(), "edit: the request must be a JSON object");
  for (const auto& [key, value] : request.items()) {
    CCGS_CHECK_INPUT(key == "remove" || key == "move" || key == "rename" || key == "merge" || key == "split" || key == "clean",
                     "edit: unknown key '" << key << "' (expected remove, move, rename, merge, split, clean)");
    if (key == "clean") {
      CCGS_CHECK_INPUT(value.is_boolean(), "edit: 'clean' must be true or false");
    } else {
      CCGS_CHECK_INPUT(value.is_array(), "edit: '" << key << "' must be a list");
    }
  }
  json done = json::array();
  // Check every id before changing anything, so a bad request leaves the scene as it was.
  // Ids are checked as 64-bit numbers: 4294967298 is not object 2.
  const auto check_id = [&](const json& id) {
    CCGS_CHECK_INPUT(id.is_number_integer(), "edit: object id " << id.dump() << " is not an integer");
    const bool fits = id.is_number_unsigned() ? id.get<std::uint64_t>() <= std::uint64_t(std::numeric_limits<sdk::label_t>::max())
                                              : id.get<std::int64_t>() > 0 &&
                                                    id.get<std::int64_t>() <= std::numeric_limits<sdk::label_t>::max();
    CCGS_CHECK_INPUT(fits, "edit: object id " << id.dump() << " is not an object id (1 to "
                                              << std::numeric_limits<sdk::label_t>::max() << ")");
    graph_->Object(id.get<sdk::label_t>());
  };
  const json removes = request.value("remove", json::array());
  const json moves = request.value("move", json::array());
  for (const auto& id : removes) check_id(id);
  for (const auto& move : moves) {
    CCGS_CHECK_INPUT(move.is_object() && move.contains("id") && move.contains("offset") && move["offset"].is_array() &&
                         move["offset"].size() == 3,
                     "edit: a move is {\"id\": ID, \"offset\": [dx, dy, dz]}, got " << move.dump());
    check_id(move["id"]);
    for (const auto& v : move["offset"]) {
      // Finite as a float too: 1e39 would move the object to infinity.
      CCGS_CHECK_INPUT(v.is_number() && std::isfinite(v.get<double>()) && std::abs(v.get<double>()) < 1e30,
                       "edit: offset " << move["offset"].dump() << " is not three finite numbers (below 1e30)");
    }
  }
  ObjectEdits(request, done);
  for (const auto& move : moves) {
    const auto id = move["id"].get<sdk::label_t>();
    if (!graph_->Find(id)) continue;  // merged away
    if (std::find(removes.begin(), removes.end(), json(id)) != removes.end()) continue;
    const std::array<float, 3> offset = {move["offset"][0].get<float>(), move["offset"][1].get<float>(),
                                         move["offset"][2].get<float>()};
    graph_->TranslateObject(id, offset);
    done.push_back({{"edit", "move"}, {"id", id}, {"offset", offset}});
  }
  for (const auto& id : removes) {
    const auto label = id.get<sdk::label_t>();
    if (!graph_->Find(label)) continue;  // listed twice
    const std::size_t count = graph_->Object(label).count();
    graph_->RemoveObject(label);
    done.push_back({{"edit", "remove"}, {"id", label}, {"gaussians", count}});
  }
  if (!done.empty()) {
    ++version_;
    Reorder();
  }
  return {{"edits", done}, {"version", version_}, {"gaussians", graph_->field().size()}};
}

fs::path ViewerScene::Save() const {
  std::lock_guard lock(mutex_);
  if (save_path_.has_parent_path()) fs::create_directories(save_path_.parent_path());
  const scene::FieldMetadata metadata = scene::MetadataOf(*graph_);
  scene::WriteFieldPly(save_path_, graph_->field(), {}, &metadata);
  return save_path_;
}

}  // namespace ccgs::viewer
