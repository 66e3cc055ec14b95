// The field file: a Gaussian segmentation field stored as a 3DGS PLY that every splat tool reads,
// with the segmentation added as extra columns, plus an optional JSON sidecar. This is the file
// `ccgs export FIELD` and `ccgs edit FIELD` read and the pipeline writes.
//
// Columns of `element vertex`, all `float` unless noted, in this order:
//   x y z nx ny nz f_dc_0..2 f_rest_0..(3*(K-1)-1) opacity scale_0..2 rot_0..3   (the 3DGS layout;
//       K = (sh_degree+1)^2, f_rest channel-major; nx ny nz are zeros)
//   int label                                                              (0 = unlabelled)
//   obj_dc_0..(identity_dim-1)    the identity encoding (Gaussian Grouping's naming), when present
// Sidecar `<stem>.field.json` beside the PLY (written only when there is something to say; a stale
// one is removed): {"format": "ccgs-field", "version": 1, "identity_dim": D,
//   "classifier": {"class_labels": [...], "bias": [...], "weights": [[...] per class]},
//   "class_names": {"<id>": "chair", ...},
//   "object_names": {"<id>": "oak table", ...}         (names the user gave, `ccgs edit --rename`),
//   "up": [x, y, z], "up_source": "cameras+plane"}   (the world's up axis, framework/scene/up_axis.h).
// Reading then writing a field reproduces every value bit for bit. The PLY and its sidecar change
// together (core::AtomicFileSet, journal `.<name>.ply.commit`): a writer killed at any moment
// leaves the old pair or the new one, and the next reader or writer finishes a pending commit.
// The sidecar records the PLY it belongs to ("ply": {"bytes": N, "checksum": "…"}); a reader
// refuses a sidecar beside another PLY (a pair mixed by hand or by a tool that is not ccgs).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "ccgs/sdk/types.h"
#include "framework/scene/up_axis.h"

namespace ccgs::scene {

struct FieldPlyOptions {
  bool identity = true;  // write the obj_dc_* columns when the field has identity encodings
  bool sidecar = true;   // write (or remove) the .field.json sidecar
};

// What a field file carries besides sdk::GaussianField.
struct FieldMetadata {
  std::map<sdk::label_t, std::string> class_names;
  std::map<sdk::label_t, std::string> object_names;  // the user's names for objects
  std::optional<UpAxis> up;  // the world's up axis, when known
};

// How a reader treats Gaussians with a NaN or infinite parameter (or a scale whose exp overflows):
// by default the file is refused, naming it and the row count; with drop_non_finite they are left
// out with a warning that counts them. Such Gaussians are never passed on to an exporter.
struct FieldReadOptions {
  bool drop_non_finite = false;
};

std::filesystem::path FieldSidecarPath(const std::filesystem::path& ply_path);

// Writes atomically. `indices`, when given, selects the Gaussians to write (in that order).
// Throws ccgs::InputError for an inconsistent field, ccgs::Error when the file cannot be written.
void WriteFieldPly(const std::filesystem::path& path, const sdk::GaussianField& field,
                   const FieldPlyOptions& options = {}, const FieldMetadata* metadata = nullptr,
                   const std::vector<std::uint32_t>* indices = nullptr);

// The PLY bytes WriteFieldPly writes (never a sidecar), to a stream: for a field served or kept in
// memory (the viewer's chunks) rather than stored.
// `up`, when given, is said in a header comment ("ccgs up +z"; the coordinates stay the field's).
void WriteFieldPly(std::ostream& out, const sdk::GaussianField& field, const FieldPlyOptions& options = {},
                   const std::vector<std::uint32_t>* indices = nullptr, const UpAxis* up = nullptr);

// Refuses (ccgs::InputError naming `out`) a field to be written at `out` whose PLY or sidecar
// would be, hold or replace the input field `input` or its sidecar (core::CheckOutputApart).
void CheckFieldOutputApart(const std::filesystem::path& out, const std::filesystem::path& input,
                           const std::string& what);

// Reads a field file (or any 3DGS PLY: a missing `label` column means every Gaussian is
// unlabelled, with a warning). Throws ccgs::InputError naming the file and the missing column.
sdk::GaussianField ReadFieldPly(const std::filesystem::path& path, FieldMetadata* metadata = nullptr,
                                const FieldReadOptions& options = {});

// Checks from the header alone that `path` is a 3DGS PLY (the columns ReadFieldPly needs, an SH
// degree 0..3), so a command can refuse a wrong file before any long step. Throws ccgs::InputError
// naming the file and the missing column.
void CheckFieldPlyHeader(const std::filesystem::path& path);

// A field file, or a labelled point cloud PLY (x y z [red green blue] label, no 3DGS columns)
// turned into a field with FieldFromPointCloud(cloud, point_scale): what `ccgs export` and
// `ccgs edit` accept, so a segmented point cloud can be exported before any optimisation.
sdk::GaussianField ReadFieldOrPointCloudPly(const std::filesystem::path& path, float point_scale,
                                            FieldMetadata* metadata = nullptr, const FieldReadOptions& options = {});

}  // namespace ccgs::scene
