// SPZ export (github.com/nianticlabs/spz, version 3, the gzip form every SPZ reader opens: Spark,
// the Niantic and Adobe libraries, splat-transform, Cesium's KHR_spz_gaussian_splats_compression).
// Files: scene.spz and, with --per-object, object_<id>.spz.
//
// The format has no room for a per-Gaussian attribute in version 3, so the object is carried by
// order: the whole-scene file holds the Gaussians grouped by object (objects in scene-graph
// order, the unlabelled ones last) and objects.json gives each object's range in it
// (`ranges`: first Gaussian and count); the per-object files are one object each.
//
// Layout, all of it one gzip stream: a 16-byte header (magic "NGSP", version 3, point count,
// SH degree, fractional bits, flags 0, reserved 0), then attribute-major
//   positions  3 x 24-bit signed fixed point, 2^-fractional_bits units (12, fewer when the
//              scene is larger than +-2048 units)
//   alphas     sigmoid(opacity) * 255
//   colours    SH DC * 0.15 * 255 + 127.5 (3 bytes)
//   scales     (log-scale + 10) * 16 (3 bytes)
//   rotations  "smallest three": index of the largest component of the unit (x, y, z, w) in the
//              top 2 bits, then the other three as sign + 9-bit magnitude / sqrt(1/2)
//   SH         degrees 1..3, coefficient-major with RGB innermost, round(128 x) + 128 in buckets of
//              8 (degree 1) and 16 (degrees 2, 3)
// in the RUB frame the format prescribes (common/frame.h). Streamed: memory stays small.
#pragma once

#include <filesystem>
#include <memory>
#include <span>

#include "exporters/common/exporter.h"

namespace ccgs::exporters {

std::unique_ptr<Exporter> MakeSpzExporter();

// Writes the Gaussians `indices` of `field` (in that order) as one SPZ file, turned so that `up`
// becomes SPZ's +Y (exporters/common/frame.h).
void WriteSpz(const std::filesystem::path& path, const sdk::GaussianField& field, std::span<const std::uint32_t> indices,
              const scene::UpAxis& up = {});

}  // namespace ccgs::exporters
