// SOG export (PlayCanvas "Splat Optimized Graphics", meta.json version 2, as SuperSplat,
// the PlayCanvas engine and splat-transform read it): scene.sog and, with --per-object,
// object_<id>.sog. A .sog is a zip (stored, not deflated: WebP is compressed already) of
//   meta.json         count, per-attribute codebooks and bounds, the files below
//   means_l/_u.webp   16-bit positions per axis after sign(x) log(|x| + 1), low and high bytes
//   quats.webp        "smallest three" of the unit (w, x, y, z): 3 bytes + 252 + largest index
//   scales.webp       indices into a 256-entry codebook of log-scales (1-D k-means)
//   sh0.webp          indices into a 256-entry codebook of SH DC terms, alpha = sigmoid(opacity)
//   ids.webp          the object id of every Gaussian, r | g << 8 | b << 16 (ccgs's; listed in
//                     meta.json under "ccgs", which the readers ignore)
// one texel per Gaussian, rows of `width` texels, in the field's own axes (SOG stores 3DGS's
// frame; PlayCanvas viewers turn it upright). The whole-scene file groups Gaussians by object,
// as SPZ does (objects.json: ranges). The SH bands above 0 are not written: SOG stores them as a
// k-means palette of up to 64k centroids whose clustering does not fit the export's time budget
// on a CPU, so SOG files render view-independent colour (use PLY, GLB or SPZ for full SH).
#pragma once

#include <filesystem>
#include <memory>
#include <span>

#include "exporters/common/exporter.h"

namespace ccgs::exporters {

std::unique_ptr<Exporter> MakeSogExporter();

// Seconds of WebP encoding among the SOG exports so far in this process (bench_export reports it).
double SogWebpSeconds();

// Writes the Gaussians `indices` of `field` (in that order) as one .sog file.
void WriteSog(const std::filesystem::path& path, const sdk::GaussianField& field, std::span<const std::uint32_t> indices);

}  // namespace ccgs::exporters
