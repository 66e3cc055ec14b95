// A list of posed pinhole cameras as JSON, the form in which a user hands ccgs the views of a field
// it did not train (benchmarks time a step on them; other tools write the same layout):
//
//   [ {"width": 640, "height": 480, "fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5,
//      "camera_to_world": [[r00, r01, r02, tx], [r10, r11, r12, ty], [r20, r21, r22, tz], [0, 0, 0, 1]]},
//     ... ]
//
// camera_to_world maps camera coordinates in OpenCV axes (x right, y down, z forward) to world
// coordinates; the last row may be omitted (3 x 4). An object {"cameras": [...]} is read too.
//
// The cameras.json that 3DGS training writes beside its point_cloud.ply is read as well: entries
// with "position" (the camera centre) and "rotation" (3 x 3 camera-to-world rotation, same axes)
// instead of camera_to_world, and no cx, cy (the principal point is then the image centre,
// (width - 1) / 2 and (height - 1) / 2, where that rasteriser puts it).
#pragma once

#include <filesystem>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::scene {

// Throws ccgs::InputError naming the file, the camera's index and the field at fault: a missing or
// non-numeric field, a non-positive size or focal length, a non-finite value, a last row other than
// (0, 0, 0, 1), or a rotation that is not proper (|R^T R - I| > 1e-3 or det R < 0).
std::vector<sdk::Camera> ReadCameraList(const std::filesystem::path& path);

// Writes atomically (the layout above, 4 x 4 matrices).
void WriteCameraList(const std::filesystem::path& path, const std::vector<sdk::Camera>& cameras);

}  // namespace ccgs::scene
