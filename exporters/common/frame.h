// The one axis convention of every export: the field is turned so that the scene's world up axis
// (scene::SceneGraph::up(), estimated per run and stored in the field's sidecar, framework/scene/
// up_axis.h) becomes the target format's up. glTF (splat and mesh files), SPZ and OBJ/PLY/STL
// meshes are +Y up (glTF's "RUB" frame: x right, y up, z back; the OpenGL / three.js frame SPZ
// stores; Blender's glTF and OBJ readers turn +Y up into their +Z up). The rotation R is the
// smallest that takes up to +Y (scene::RotationToYUp): a field with up +z is exported as
// (x, z, -y); one with OpenCV's up -y (the default for a field without a recorded axis) as
// (x, -y, -z). It is baked into the data:
//   position p                 -> R p                  (normals likewise)
//   orientation q (w, x, y, z) -> q_R q                (for an axis flip R: R q R^T = (w, R (x, y, z)),
//                                                       the same ellipsoid, and the form Niantic's SPZ
//                                                       library converts with, so a round trip gives
//                                                       the field's quaternion back)
//   SH coefficients            -> rotated with the scene (scene::ShRotation)
// PLY splats, point clouds and SOG keep the field's axes (the tools that read them, SuperSplat and
// PlayCanvas included, expect 3DGS's own frame); the splat PLY records the up axis in a comment.
// objects.json says which file is in which frame.
#pragma once

#include <array>
#include <string>

#include "framework/scene/scene_graph.h"
#include "framework/scene/sh_rotation.h"
#include "framework/scene/up_axis.h"

namespace ccgs::exporters {

class ExportFrame {
 public:
  // The field's axes, unchanged.
  explicit ExportFrame(int sh_degree);
  // Turns `up` into +Y (glTF's up).
  ExportFrame(const scene::UpAxis& up, int sh_degree);
  // The frame of glTF / SPZ / mesh files: +Y up unless y_up is false (glTF's --no-y-up).
  static ExportFrame YUp(const scene::SceneGraph& scene, bool y_up = true);

  bool identity() const { return identity_; }
  const scene::Mat3d& rotation() const { return r_; }
  // Text for a file's metadata: what was done to the field's axes.
  std::string Description() const;

  void Position(const float* p, float* out) const {
    const float x = p[0], y = p[1], z = p[2];
    for (int a = 0; a < 3; ++a) out[a] = static_cast<float>(r_[a * 3] * x + r_[a * 3 + 1] * y + r_[a * 3 + 2] * z);
  }
  // (w, x, y, z) in, unit (x, y, z, w) out (identity for a zero quaternion).
  void Rotation(const float* wxyz, float* xyzw) const;
  // One Gaussian's SH block [k * 3], coefficient-major, RGB innermost, into out [k * 3].
  void Sh(const float* sh, int k, float* out) const;
  // The axis-aligned box of the converted box.
  scene::Bounds Box(const scene::Bounds& b) const;

 private:
  ExportFrame(const scene::Mat3d& rotation, std::string up_name, int sh_degree);

  scene::Mat3d r_;
  std::array<double, 4> q_;  // r_ as a unit quaternion (w, x, y, z)
  bool identity_ = true;
  bool diagonal_ = true;     // r_ only flips axes
  std::string up_name_;      // the field's up axis ("" for the identity)
  scene::ShRotation sh_;
};

}  // namespace ccgs::exporters
