// 3D instance ground truth read from a PLY file, whichever of the two shapes it takes:
//  - a labelled point cloud: vertices with `x y z` and an integer `label` (the generator's
//    gt_point_cloud.ply, CloudCompare or Open3D exports);
//  - a mesh whose faces carry `object_id`, the shape of Replica's habitat/mesh_semantic.ply
//    (quads, `vertex_indices` list plus `int object_id` per face). Each vertex takes the object of
//    most of the faces around it (ties go to the smaller id), so the points keep the mesh's
//    density; a vertex no face uses, or one whose faces all have a negative id, is unlabelled
//    (kNoObject). Ids are kept as stored: they are the ids Semantic-NeRF's semantic_instance
//    images of the same scene hold.
#pragma once

#include <filesystem>

#include "ccgs/sdk/types.h"

namespace ccgs::io {

// Throws ccgs::InputError naming the file: no vertex element, neither `label` nor faces with
// `object_id`, a face naming a vertex the file does not have, an id beyond the label range.
sdk::SegmentedPointCloud ReadInstanceGroundTruthPly(const std::filesystem::path& path);

// Replica's instance mesh for a Semantic-NeRF sequence folder: habitat/mesh_semantic.ply in the
// sequence folder or in one of its two parents (room_0/Sequence_1/ beside room_0/habitat/, or
// vMAP's room_0/imap/00/). Returns an empty path when there is none.
std::filesystem::path FindReplicaInstanceMesh(const std::filesystem::path& sequence_dir);

}  // namespace ccgs::io
