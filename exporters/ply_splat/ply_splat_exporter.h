// 3DGS PLY export: the standard splat layout every splat tool reads (SuperSplat, splat-transform,
// three.js viewers) followed by `int label` — scene.ply and, per object, object_<id>.ply. The
// layout is framework/scene/field_ply.h's, without the identity columns and the sidecar.
#pragma once

#include <memory>

#include "exporters/common/exporter.h"

namespace ccgs::exporters {

std::unique_ptr<Exporter> MakePlySplatExporter();

}  // namespace ccgs::exporters
