// The one axis convention of every export that has one by specification: glTF (splat and mesh
// files) and SPZ are right-handed "RUB" (x right, y up, z back: glTF's +Y up, the OpenGL /
// three.js frame SPZ stores), while fields use OpenCV/COLMAP axes "RDF" (x right, y down,
// z forward). The conversion is a rotation of 180 degrees about x, baked into the data:
//   position (x, y, z)        -> (x, -y, -z)           (normals likewise)
//   orientation q (w, x, y, z) -> (w, x, -y, -z)        (R q R^T; the same ellipsoid as R q, since
//                                                         R only flips local axes; it is the form
//                                                         Niantic's SPZ library converts with, so a
//                                                         round trip gives the field's quaternion back)
//   SH coefficients            -> rotated with the scene (a sign per basis function)
// PLY splats, point clouds, SOG and OBJ/PLY/STL meshes keep the field's axes (the tools that read
// them, SuperSplat and PlayCanvas included, expect 3DGS's own frame). objects.json says which
// file is in which frame.
#pragma once

#include <array>
#include <string>

#include "framework/scene/scene_graph.h"
#include "framework/scene/sh_rotation.h"

namespace ccgs::exporters {

class ExportFrame {
 public:
  // to_rub false keeps the field's axes (glTF's --no-y-up).
  ExportFrame(bool to_rub, int sh_degree);

  bool to_rub() const { return to_rub_; }
  // Text for a file's metadata: what was done to the field's axes.
  std::string Description() const;

  void Position(const float* p, float* out) const {
    out[0] = p[0];
    out[1] = to_rub_ ? -p[1] : p[1];
    out[2] = to_rub_ ? -p[2] : p[2];
  }
  // (w, x, y, z) in, unit (x, y, z, w) out (identity for a zero quaternion).
  void Rotation(const float* wxyz, float* xyzw) const;
  // One Gaussian's SH block [k * 3], coefficient-major, RGB innermost, into out [k * 3].
  void Sh(const float* sh, int k, float* out) const;
  // The axis-aligned box of the converted points.
  scene::Bounds Box(const scene::Bounds& b) const;

 private:
  bool to_rub_;
  scene::ShRotation sh_;
};

}  // namespace ccgs::exporters
