#include "framework/scene/scene_graph.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "framework/algorithms/point_index.h"
#include "framework/core/check.h"
#include "framework/io/image_io.h"
#include "framework/scene/sh_rotation.h"

namespace ccgs::scene {

void Bounds::Add(const float* p) {
  for (int a = 0; a < 3; ++a) {
    min[a] = std::min(min[a], p[a]);
    max[a] = std::max(max[a], p[a]);
  }
}

std::array<float, 3> Bounds::Center() const {
  if (empty()) return {0, 0, 0};
  return {0.5f * (min[0] + max[0]), 0.5f * (min[1] + max[1]), 0.5f * (min[2] + max[2])};
}

Bounds BodyBounds(const sdk::GaussianField& field, std::span<const std::uint32_t> gaussians) {
  constexpr std::size_t kFewest = 20;
  constexpr double kTrim = 0.01;  // share of the opacity left out at each end of each axis
  if (gaussians.size() < kFewest) {
    Bounds all;
    for (const std::uint32_t i : gaussians) all.Add(&field.means[i * 3]);
    return all;
  }
  std::vector<double> weight(gaussians.size());
  double total = 0;
  for (std::size_t k = 0; k < gaussians.size(); ++k) {
    weight[k] = 1.0 / (1.0 + std::exp(-double(field.opacity_logits[gaussians[k]])));
    total += weight[k];
  }
  if (!(total > 0)) std::fill(weight.begin(), weight.end(), 1.0), total = static_cast<double>(weight.size());
  Bounds body;
  std::vector<std::uint32_t> order(gaussians.size());
  for (int a = 0; a < 3; ++a) {
    for (std::uint32_t k = 0; k < order.size(); ++k) order[k] = k;
    const auto coordinate = [&](std::uint32_t k) { return field.means[gaussians[k] * 3 + a]; };
    std::sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) { return coordinate(x) < coordinate(y); });
    // The first centre past kTrim of the weight from below, and the same from above.
    double below = 0, above = 0;
    std::size_t lo = 0, hi = order.size() - 1;
    while (lo < hi && (below += weight[order[lo]]) < kTrim * total) ++lo;
    while (hi > lo && (above += weight[order[hi]]) < kTrim * total) --hi;
    body.min[a] = coordinate(order[lo]);
    body.max[a] = coordinate(order[hi]);
  }
  return body;
}

sdk::GaussianField SubsetField(const sdk::GaussianField& f, std::span<const std::uint32_t> indices) {
  sdk::GaussianField out;
  out.sh_degree = f.sh_degree;
  out.identity_dim = f.identity_dim;
  out.classifier_weights = f.classifier_weights;
  out.classifier_bias = f.classifier_bias;
  out.class_labels = f.class_labels;
  const std::size_t m = indices.size();
  const std::size_t sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  const std::size_t id_per = f.identity.empty() ? 0 : static_cast<std::size_t>(f.identity_dim);
  out.means.resize(m * 3);
  out.log_scales.resize(m * 3);
  out.rotations.resize(m * 4);
  out.opacity_logits.resize(m);
  out.sh.resize(m * sh_per);
  out.identity.resize(m * id_per);
  out.labels.resize(m);
  auto copy = [](const std::vector<float>& from, std::vector<float>& to, std::size_t per, std::size_t src,
                 std::size_t dst) {
    std::copy_n(from.begin() + src * per, per, to.begin() + dst * per);
  };
  for (std::size_t j = 0; j < m; ++j) {
    const std::size_t i = indices[j];
    CCGS_CHECK(i < f.size(), "SubsetField: index " << i << " is past the field's " << f.size() << " Gaussians");
    copy(f.means, out.means, 3, i, j);
    copy(f.log_scales, out.log_scales, 3, i, j);
    copy(f.rotations, out.rotations, 4, i, j);
    out.opacity_logits[j] = f.opacity_logits[i];
    copy(f.sh, out.sh, sh_per, i, j);
    if (id_per) copy(f.identity, out.identity, id_per, i, j);
    out.labels[j] = f.labels[i];
  }
  return out;
}

void CheckObjectName(sdk::label_t id, const std::string& name) {
  CCGS_CHECK_INPUT(!name.empty(), "object " << id << ": the name is empty");
  CCGS_CHECK_INPUT(name.size() <= 200, "object " << id << ": the name has " << name.size() << " bytes (at most 200)");
  for (const unsigned char c : name) {
    CCGS_CHECK_INPUT(c >= 0x20 && c != 0x7f, "object " << id << ": the name has a control character");
  }
}

SceneGraph::SceneGraph(sdk::GaussianField field, std::map<sdk::label_t, std::string> class_names)
    : field_(std::move(field)), class_names_(std::move(class_names)) {
  CheckField(field_, "scene graph field");
  CCGS_CHECK_INPUT(field_.size() < (std::size_t{1} << 32), "scene graph field: " << field_.size()
                                                                              << " Gaussians is more than 2^32");
  Rebuild();
}

sdk::GaussianField SceneGraph::ReleaseField() {
  sdk::GaussianField out = std::move(field_);
  field_ = sdk::GaussianField{};
  Rebuild();
  return out;
}

void SceneGraph::Rebuild() {
  objects_.clear();
  unlabelled_ = ObjectNode{};
  unlabelled_.name = "unlabelled";
  const std::size_t n = field_.size();
  // Two passes: count per id, then fill, so each node's index list is allocated once.
  std::map<sdk::label_t, std::size_t> counts;
  for (std::size_t i = 0; i < n; ++i) ++counts[field_.labels[i]];
  std::map<sdk::label_t, std::size_t> slot;
  for (const auto& [id, count] : counts) {
    ObjectNode* node = &unlabelled_;
    if (id != sdk::kNoObject) {
      slot[id] = objects_.size();
      objects_.emplace_back();
      node = &objects_.back();
      node->id = id;
    }
    node->gaussians.reserve(count);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const sdk::label_t id = field_.labels[i];
    ObjectNode& node = id == sdk::kNoObject ? unlabelled_ : objects_[slot[id]];
    node.gaussians.push_back(static_cast<std::uint32_t>(i));
    node.bounds.Add(&field_.means[i * 3]);
  }
  unlabelled_.body = BodyBounds(field_, unlabelled_.gaussians);
  for (ObjectNode& node : objects_) {
    node.body = BodyBounds(field_, node.gaussians);
    node.color = io::LabelColour(node.id);
    const auto it = class_names_.find(node.id);
    node.class_name = it == class_names_.end() ? "" : it->second;
    node.name = NameOf(node);
  }
}

std::string SceneGraph::NameOf(const ObjectNode& node) const {
  if (const auto it = object_names_.find(node.id); it != object_names_.end()) return it->second;
  return (node.class_name.empty() ? std::string("object") : node.class_name) + "_" + std::to_string(node.id);
}

void SceneGraph::SetObjectNames(std::map<sdk::label_t, std::string> names) {
  for (const auto& [id, name] : names) CheckObjectName(id, name);
  object_names_ = std::move(names);
  for (ObjectNode& node : objects_) node.name = NameOf(node);
}

CleanSummary SceneGraph::CleanObjects(const CleanOptions& options) {
  CleanSummary summary = CleanObjectLabels(field_, options);
  if (summary.moved > 0) Rebuild();
  return summary;
}

void SceneGraph::RenameObject(sdk::label_t id, const std::string& name) {
  ObjectNode& node = MutableObject(id);
  CheckObjectName(id, name);
  object_names_[id] = name;
  node.name = name;
}

std::size_t SceneGraph::MergeObjects(sdk::label_t kept, sdk::label_t absorbed) {
  Object(kept);
  const std::size_t moved = Object(absorbed).count();
  CCGS_CHECK_INPUT(kept != absorbed, "merge: object " << kept << " cannot be merged with itself");
  for (sdk::label_t& label : field_.labels) {
    if (label == absorbed) label = kept;
  }
  // Renders segment by the classifier: its class of the absorbed object now means the kept one.
  for (sdk::label_t& label : field_.class_labels) {
    if (label == absorbed) label = kept;
  }
  class_names_.erase(absorbed);
  object_names_.erase(absorbed);
  Rebuild();
  return moved;
}

std::vector<sdk::label_t> SceneGraph::SplitObject(sdk::label_t id, double radius, std::size_t min_gaussians) {
  const ObjectNode& node = Object(id);
  CCGS_CHECK_INPUT(radius >= 0 && std::isfinite(radius), "split of object " << id << ": the radius must be >= 0, got " << radius);
  if (radius == 0) radius = CleanOptions{}.radius_factor * algorithms::MedianSpacing(field_.means);
  std::vector<sdk::label_t> created;
  if (!(radius > 0)) return created;
  const auto clusters = SpatialClusters(field_.means, node.gaussians, radius);
  sdk::label_t next = objects_.back().id;
  for (const sdk::label_t label : field_.class_labels) next = std::max(next, label);
  for (std::size_t c = 1; c < clusters.size(); ++c) {
    if (clusters[c].size() < std::max<std::size_t>(min_gaussians, 1)) continue;
    CCGS_CHECK_INPUT(next < std::numeric_limits<sdk::label_t>::max(), "split of object " << id << ": no object id left");
    ++next;
    for (const std::uint32_t i : clusters[c]) field_.labels[i] = next;
    created.push_back(next);
  }
  if (!created.empty()) Rebuild();
  return created;
}

const ObjectNode* SceneGraph::Find(sdk::label_t id) const {
  if (id == sdk::kNoObject) return nullptr;
  const auto it = std::lower_bound(objects_.begin(), objects_.end(), id,
                                   [](const ObjectNode& node, sdk::label_t v) { return node.id < v; });
  return it != objects_.end() && it->id == id ? &*it : nullptr;
}

const ObjectNode& SceneGraph::Object(sdk::label_t id) const {
  const ObjectNode* node = Find(id);
  if (!node) {
    std::ostringstream ids;
    for (std::size_t i = 0; i < objects_.size() && i < 40; ++i) ids << (i ? ", " : "") << objects_[i].id;
    if (objects_.size() > 40) ids << ", … (" << objects_.size() << " objects)";
    CCGS_CHECK_INPUT(false, "object id " << id << " is not in the scene; its objects are: "
                                         << (objects_.empty() ? std::string("none") : ids.str()));
  }
  return *node;
}

ObjectNode& SceneGraph::MutableObject(sdk::label_t id) { return const_cast<ObjectNode&>(Object(id)); }

std::vector<sdk::label_t> SceneGraph::ObjectIds() const {
  std::vector<sdk::label_t> ids;
  ids.reserve(objects_.size());
  for (const auto& node : objects_) ids.push_back(node.id);
  return ids;
}

void SceneGraph::SetClassName(sdk::label_t id, std::string class_name) {
  ObjectNode& node = MutableObject(id);
  class_names_[id] = class_name;
  node.class_name = std::move(class_name);
  node.name = NameOf(node);
}

void SceneGraph::RemoveObject(sdk::label_t id) {
  Object(id);  // throws for an unknown id
  std::vector<std::uint32_t> keep;
  keep.reserve(field_.size());
  for (std::size_t i = 0; i < field_.size(); ++i) {
    if (field_.labels[i] != id) keep.push_back(static_cast<std::uint32_t>(i));
  }
  field_ = SubsetField(field_, keep);
  class_names_.erase(id);
  object_names_.erase(id);
  Rebuild();
}

void SceneGraph::TranslateObject(sdk::label_t id, const std::array<float, 3>& offset) {
  ObjectNode& node = MutableObject(id);
  for (const std::uint32_t i : node.gaussians) {
    for (int a = 0; a < 3; ++a) field_.means[i * 3 + a] += offset[a];
  }
  for (Bounds* box : {&node.bounds, &node.body}) {
    for (int a = 0; a < 3; ++a) {
      box->min[a] += offset[a];
      box->max[a] += offset[a];
    }
  }
}

void SceneGraph::RotateObject(sdk::label_t id, const std::array<double, 4>& q) {
  RotateObject(id, q, Object(id).bounds.Center());
}

void SceneGraph::RotateObject(sdk::label_t id, const std::array<double, 4>& q, const std::array<float, 3>& pivot) {
  ObjectNode& node = MutableObject(id);
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  CCGS_CHECK_INPUT(norm > 0 && std::isfinite(norm), "rotation of object " << id << ": the quaternion is zero or not finite");
  const std::array<double, 4> r = {q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm};
  const auto m = QuaternionToMatrix(r);
  const ShRotation sh_rotation(m, field_.sh_degree);
  const std::size_t sh_per = static_cast<std::size_t>(field_.sh_coefficients()) * 3;
  node.bounds = Bounds{};
  for (const std::uint32_t i : node.gaussians) {
    float* p = &field_.means[i * 3];
    const double d[3] = {p[0] - pivot[0], p[1] - pivot[1], p[2] - pivot[2]};
    for (int a = 0; a < 3; ++a) {
      p[a] = static_cast<float>(m[a * 3] * d[0] + m[a * 3 + 1] * d[1] + m[a * 3 + 2] * d[2] + pivot[a]);
    }
    node.bounds.Add(p);
    float* g = &field_.rotations[i * 4];
    const auto turned = QuaternionMultiply(r, {g[0], g[1], g[2], g[3]});
    for (int a = 0; a < 4; ++a) g[a] = static_cast<float>(turned[a]);
    sh_rotation.Apply(&field_.sh[i * sh_per]);
  }
  node.body = BodyBounds(field_, node.gaussians);
}

sdk::GaussianField SceneGraph::ExtractObject(sdk::label_t id) const { return SubsetField(field_, Object(id).gaussians); }

void ApplyMetadata(SceneGraph& graph, const FieldMetadata& metadata) {
  for (const auto& [id, name] : metadata.class_names) {
    if (!graph.class_names().contains(id) && graph.Find(id)) graph.SetClassName(id, name);
  }
  graph.SetObjectNames(metadata.object_names);
  if (metadata.up) graph.set_up(*metadata.up);
}

FieldMetadata MetadataOf(const SceneGraph& graph) {
  FieldMetadata metadata;
  metadata.class_names = graph.class_names();
  metadata.object_names = graph.object_names();
  metadata.up = graph.up();
  return metadata;
}

}  // namespace ccgs::scene
