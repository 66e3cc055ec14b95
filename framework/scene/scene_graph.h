// The scene graph over a Gaussian segmentation field: a root (the scene), one node per object id
// and one node for the unlabelled Gaussians, each knowing its display colour, bounding box and the
// Gaussians it owns. It owns the field, so edits (remove, move, rotate, extract an object) keep
// the field and the nodes consistent. Exporters read a SceneGraph, never the optimiser.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "ccgs/sdk/types.h"
#include "framework/scene/field_check.h"
#include "framework/scene/field_ply.h"
#include "framework/scene/object_cleaning.h"
#include "framework/scene/up_axis.h"

namespace ccgs::scene {

// Axis-aligned box; empty (min > max) until a point is added.
struct Bounds {
  std::array<float, 3> min = {1e30f, 1e30f, 1e30f};
  std::array<float, 3> max = {-1e30f, -1e30f, -1e30f};

  bool empty() const { return min[0] > max[0]; }
  void Add(const float* p);
  std::array<float, 3> Center() const;
};

struct ObjectNode {
  sdk::label_t id = sdk::kNoObject;  // kNoObject for the node of unlabelled Gaussians
  std::string name;                  // the user's name (RenameObject), else "<class>_<id>" when the class is
                                     // known, else "object_<id>"; "unlabelled" for the unlabelled node
  std::string class_name;            // empty when unknown
  std::array<std::uint8_t, 3> color = {0, 0, 0};  // display colour (io::LabelColour of the id)
  Bounds bounds;                                   // of every Gaussian centre
  Bounds body;                                     // of the object's body (BodyBounds): what objects.json,
                                                   // the glTF extras and the viewer show as its box
  std::vector<std::uint32_t> gaussians;            // ascending indices into the field

  std::size_t count() const { return gaussians.size(); }
};

// The box of an object's body: on each axis, the span between the 1% and 99% points of its
// Gaussians' opacity (a Gaussian's share is its opacity after the sigmoid), so the faint haze a
// splat keeps a few centimetres around every object (Gaussians of opacity ~0.1 that barely show)
// does not swell the box; the box of every centre is Bounds. Unweighted when every opacity is 0;
// every centre for fewer than 20 Gaussians.
Bounds BodyBounds(const sdk::GaussianField& field, std::span<const std::uint32_t> gaussians);

// Throws ccgs::InputError when `name` cannot name object `id` (empty, over 200 bytes, control characters).
void CheckObjectName(sdk::label_t id, const std::string& name);

// The Gaussians at `indices` (in that order) as a field of their own; the classifier is kept.
sdk::GaussianField SubsetField(const sdk::GaussianField& field, std::span<const std::uint32_t> indices);

class SceneGraph {
 public:
  // Takes the field (move it in: the graph owns it). Checks it with CheckField.
  explicit SceneGraph(sdk::GaussianField field, std::map<sdk::label_t, std::string> class_names = {});

  const std::string& name() const { return name_; }
  void set_name(std::string name) { name_ = std::move(name); }

  const sdk::GaussianField& field() const { return field_; }
  // Hands the (edited) field back, leaving the graph empty.
  sdk::GaussianField ReleaseField();

  // Labelled objects, ascending id (objects with no Gaussian do not appear).
  const std::vector<ObjectNode>& objects() const { return objects_; }
  // The node of the Gaussians with label kNoObject (possibly with none).
  const ObjectNode& unlabelled() const { return unlabelled_; }
  const ObjectNode* Find(sdk::label_t id) const;
  // Throws ccgs::InputError listing the ids that exist when `id` is not an object of the scene.
  const ObjectNode& Object(sdk::label_t id) const;
  std::vector<sdk::label_t> ObjectIds() const;

  // The world's up direction in field coordinates (the sidecar's; OpenCV's -y when unknown).
  // Exporters turn it into the target format's up (exporters/common/frame.h).
  const UpAxis& up() const { return up_; }
  void set_up(UpAxis up) { up_ = std::move(up); }

  const std::map<sdk::label_t, std::string>& class_names() const { return class_names_; }
  void SetClassName(sdk::label_t id, std::string class_name);
  // Names the user gave objects (RenameObject), by id; kept in the field's sidecar.
  const std::map<sdk::label_t, std::string>& object_names() const { return object_names_; }
  void SetObjectNames(std::map<sdk::label_t, std::string> names);

  // Edits. Each throws ccgs::InputError for an id that is not an object of the scene.
  // Removes the object's Gaussians from the field.
  void RemoveObject(sdk::label_t id);
  // Moves the object's Gaussians by `offset` (field units).
  void TranslateObject(sdk::label_t id, const std::array<float, 3>& offset);
  // Rotates the object's Gaussians about `pivot` by the unit quaternion (w, x, y, z): centres,
  // orientations and the view-dependent SH coefficients all turn with it.
  void RotateObject(sdk::label_t id, const std::array<double, 4>& rotation_wxyz,
                    const std::array<float, 3>& pivot);
  // Same, about the centre of the object's bounding box.
  void RotateObject(sdk::label_t id, const std::array<double, 4>& rotation_wxyz);
  // The object's Gaussians as a field of their own (the scene is unchanged).
  sdk::GaussianField ExtractObject(sdk::label_t id) const;
  // Relabels the strays of every object (scene/object_cleaning.h); boxes then bound the objects.
  CleanSummary CleanObjects(const CleanOptions& options = {});
  // Gives the object a name (non-empty, at most 200 bytes, no control characters), which every
  // export carries (objects.json, the glTF node and name table).
  void RenameObject(sdk::label_t id, const std::string& name);
  // Moves every Gaussian of `absorbed` into `kept` (its name and class stay kept's; the
  // classifier's class of `absorbed` becomes `kept`'s too). Returns the Gaussians moved.
  std::size_t MergeObjects(sdk::label_t kept, sdk::label_t absorbed);
  // Splits the object into its spatial clusters (linking radius `radius`; 0: 3x the field's
  // spacing): the largest keeps the id, every other cluster of at least `min_gaussians` gets a new
  // id (above every id in use), smaller ones stay with the largest. Returns the new ids.
  std::vector<sdk::label_t> SplitObject(sdk::label_t id, double radius = 0, std::size_t min_gaussians = 20);

 private:
  void Rebuild();
  ObjectNode& MutableObject(sdk::label_t id);
  std::string NameOf(const ObjectNode& node) const;

  std::string name_ = "scene";
  sdk::GaussianField field_;
  std::map<sdk::label_t, std::string> class_names_;
  std::map<sdk::label_t, std::string> object_names_;
  UpAxis up_;
  std::vector<ObjectNode> objects_;
  ObjectNode unlabelled_;
};

// A field file's metadata onto a graph (class names, the user's object names, the up axis) and back.
void ApplyMetadata(SceneGraph& graph, const FieldMetadata& metadata);
FieldMetadata MetadataOf(const SceneGraph& graph);

}  // namespace ccgs::scene
