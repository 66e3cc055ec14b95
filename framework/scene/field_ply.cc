#include "framework/scene/field_ply.h"

#include <nlohmann/json.hpp>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numeric>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/core/output_paths.h"
#include "framework/io/input_file.h"
#include "framework/io/ply.h"
#include "framework/scene/ply_stream.h"
#include "framework/scene/field_check.h"
#include "framework/scene/field_from_point_cloud.h"

namespace ccgs::scene {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kDefaultIdentityDim = sdk::GaussianField{}.identity_dim;

std::string Name(const char* prefix, int i) { return std::string(prefix) + std::to_string(i); }

// Number of consecutive columns prefix0, prefix1, … present in the element.
int CountColumns(const io::PlyElement& vertex, const char* prefix) {
  int n = 0;
  while (vertex.Has(Name(prefix, n))) ++n;
  return n;
}

// Refuses a numbered column family with a gap (obj_dc_0, obj_dc_2): the columns after the gap
// would be dropped without a word.
void CheckNoGap(const io::PlyElement& vertex, const char* prefix, const fs::path& path) {
  const int count = CountColumns(vertex, prefix);
  const std::string p = prefix;
  for (const auto& property : vertex.properties()) {
    if (property.name.rfind(p, 0) != 0) continue;
    const std::string digits = property.name.substr(p.size());
    if (digits.empty() || digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    CCGS_CHECK_INPUT(std::stoi(digits) < count,
                     path.string() << ": column '" << property.name << "' follows a gap ('" << p << count
                                   << "' is missing); the " << p << "* columns are numbered 0, 1, 2, … without a gap");
  }
}

}  // namespace

fs::path FieldSidecarPath(const fs::path& ply_path) {
  fs::path sidecar = ply_path;
  sidecar.replace_extension(".field.json");
  return sidecar;
}

namespace {
// The journal that makes a field file and its sidecar change together (core::AtomicFileSet).
fs::path FieldJournalPath(const fs::path& ply_path) {
  return ply_path.parent_path() / ("." + ply_path.filename().string() + ".commit");
}
}  // namespace

void WriteFieldPly(std::ostream& out, const sdk::GaussianField& field, const FieldPlyOptions& options,
                   const std::vector<std::uint32_t>* indices, const UpAxis* up) {
  CheckField(field, "the field");
  const std::size_t n = indices ? indices->size() : field.size();
  auto row = [&](std::size_t r) -> std::size_t { return indices ? (*indices)[r] : r; };
  const int k = field.sh_coefficients();
  const bool identity = options.identity && !field.identity.empty() && field.identity_dim > 0;
  const std::size_t id_dim = static_cast<std::size_t>(field.identity_dim);

  // Columns in file order, then rows streamed straight from the field.
  std::vector<PlyColumn> columns;
  for (const char* name : {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"}) columns.push_back({name});
  for (int j = 0; j < 3 * (k - 1); ++j) columns.push_back({Name("f_rest_", j)});
  for (const char* name : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    columns.push_back({name});
  }
  columns.push_back({"label", io::PlyType::kInt32});
  if (identity) {
    for (std::size_t d = 0; d < id_dim; ++d) columns.push_back({Name("obj_dc_", static_cast<int>(d))});
  }
  const std::size_t sh_per = static_cast<std::size_t>(k) * 3;
  const std::size_t floats_per_row = PlyRowBytes(columns) / 4;
  std::vector<std::string> comments = {"ccgs Gaussian segmentation field: 3DGS layout, int label (0 = unlabelled)"};
  // The coordinates stay the field's (3DGS tools expect their own frame); the up axis is said.
  if (up) comments.push_back("ccgs up " + up->Name() + " (world up axis in these coordinates)");
  WritePlyRows(out, comments, "vertex",
               columns, n, [&](std::size_t begin, std::size_t end, char* out) {
                 float* o = reinterpret_cast<float*>(out);
                 for (std::size_t r = begin; r < end; ++r, o += floats_per_row) {
                   const std::size_t i = row(r);
                   const float* sh = &field.sh[i * sh_per];
                   std::memcpy(o, &field.means[i * 3], 12);
                   o[3] = o[4] = o[5] = 0.0f;
                   std::memcpy(o + 6, sh, 12);
                   float* rest = o + 9;
                   // f_rest is channel-major: all red coefficients, then green, then blue.
                   for (int c = 0; c < 3; ++c) {
                     for (int j = 1; j < k; ++j) *rest++ = sh[j * 3 + c];
                   }
                   rest[0] = field.opacity_logits[i];
                   std::memcpy(rest + 1, &field.log_scales[i * 3], 12);
                   std::memcpy(rest + 4, &field.rotations[i * 4], 16);
                   std::memcpy(rest + 8, &field.labels[i], 4);
                   if (identity) std::memcpy(rest + 9, &field.identity[i * id_dim], id_dim * 4);
                 }
               });

}

void WriteFieldPly(const fs::path& path, const sdk::GaussianField& field, const FieldPlyOptions& options,
                   const FieldMetadata* metadata, const std::vector<std::uint32_t>* indices) {
  CheckField(field, path.string());
  const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  CCGS_CHECK_INPUT(fs::is_directory(parent), path.string() << ": output folder " << parent.string() << " does not exist");
  core::CompleteFileSet(FieldJournalPath(path));
  core::RemoveStaleTemporaries(path);
  core::RemoveStaleTemporaries(FieldSidecarPath(path));
  core::RemoveStaleTemporaries(FieldJournalPath(path));  // a journal a killed writer had half-written
  core::AtomicFileSet files(FieldJournalPath(path));
  const fs::path staged = files.Stage(path);
  {
    std::ofstream out(staged, std::ios::binary | std::ios::trunc);
    CCGS_CHECK(out, path.string() << ": cannot open " << staged.string() << " for writing");
    WriteFieldPly(out, field, options, indices, metadata && metadata->up ? &*metadata->up : nullptr);
    out.flush();
    CCGS_CHECK(out.good(), path.string() << ": write failed (disk full?)");
  }
  const bool identity = options.identity && !field.identity.empty() && field.identity_dim > 0;
  const std::size_t id_dim = static_cast<std::size_t>(field.identity_dim);
  const fs::path sidecar_path = FieldSidecarPath(path);
  if (!options.sidecar) {
    files.Commit();
    return;
  }
  const bool has_classifier = !field.class_labels.empty();
  const bool has_names = metadata && !metadata->class_names.empty();
  const bool odd_dim = !identity && field.identity_dim != kDefaultIdentityDim;
  const bool has_up = metadata && metadata->up;
  const bool has_object_names = metadata && !metadata->object_names.empty();
  if (!has_classifier && !has_names && !odd_dim && !has_up && !has_object_names) {
    files.Remove(sidecar_path);  // a stale sidecar would attach the wrong classifier on reading
    files.Commit();
    return;
  }
  const core::FileDigest ply = core::DigestFile(staged);
  json doc = {{"format", "ccgs-field"},
              {"version", 1},
              {"identity_dim", field.identity_dim},
              {"ply", {{"bytes", ply.bytes}, {"checksum", ply.checksum}}}};
  if (has_classifier) {
    json weights = json::array();
    for (std::size_t c = 0; c < field.class_labels.size(); ++c) {
      weights.push_back(std::vector<float>(field.classifier_weights.begin() + c * id_dim,
                                           field.classifier_weights.begin() + (c + 1) * id_dim));
    }
    doc["classifier"] = {{"class_labels", field.class_labels}, {"bias", field.classifier_bias}, {"weights", weights}};
  }
  if (has_names) {
    json names = json::object();
    for (const auto& [id, name] : metadata->class_names) names[std::to_string(id)] = name;
    doc["class_names"] = names;
  }
  if (has_object_names) {
    json names = json::object();
    for (const auto& [id, name] : metadata->object_names) names[std::to_string(id)] = name;
    doc["object_names"] = names;
  }
  if (has_up) {
    doc["up"] = metadata->up->up;
    doc["up_source"] = metadata->up->source;
  }
  // max_digits10 output keeps every float exact through the text.
  {
    const fs::path staged_sidecar = files.Stage(sidecar_path);
    std::ofstream out(staged_sidecar, std::ios::trunc);
    out << doc.dump(1) << "\n";
    out.flush();
    CCGS_CHECK(out.good(), sidecar_path.string() << ": write failed (disk full?)");
  }
  files.Commit();
}

namespace {

void KeepRows(sdk::GaussianField& f, const std::vector<std::size_t>& rows) {
  const auto keep = [&](auto& values, std::size_t per) {
    if (values.empty() || per == 0) return;
    std::size_t out = 0;
    for (const std::size_t r : rows) {
      std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(r * per), per, values.begin() + static_cast<std::ptrdiff_t>(out * per));
      ++out;
    }
    values.resize(rows.size() * per);
  };
  keep(f.means, 3);
  keep(f.log_scales, 3);
  keep(f.rotations, 4);
  keep(f.opacity_logits, 1);
  keep(f.sh, static_cast<std::size_t>(f.sh_coefficients()) * 3);
  keep(f.labels, 1);
  keep(f.identity, static_cast<std::size_t>(f.identity_dim));
}

// Refuses (or drops, when asked) Gaussians with non-finite parameters.
void CheckFinite(sdk::GaussianField& field, const fs::path& path, const FieldReadOptions& options) {
  std::vector<std::size_t> finite;
  finite.reserve(field.size());
  std::size_t first_bad = field.size();
  for (std::size_t r = 0; r < field.size(); ++r) {
    if (FiniteGaussian(field, r)) {
      finite.push_back(r);
    } else if (first_bad == field.size()) {
      first_bad = r;
    }
  }
  const std::size_t bad = field.size() - finite.size();
  if (bad == 0) return;
  CCGS_CHECK_INPUT(options.drop_non_finite,
                   path.string() << ": " << bad << " of " << field.size()
                                 << " Gaussians have a NaN or infinite parameter (first in row " << first_bad
                                 << "); pass --drop-non-finite to leave them out");
  CCGS_WARN(path.string() << ": left out " << bad << " of " << field.size()
                          << " Gaussians with a NaN or infinite parameter");
  KeepRows(field, finite);
}

}  // namespace

void CheckFieldOutputApart(const fs::path& out, const fs::path& input, const std::string& what) {
  const std::vector<core::InputPath> inputs = {{input, "the field", false},
                                               {FieldSidecarPath(input), "the field's sidecar", false}};
  core::CheckOutputApart(out, what, inputs);
  core::CheckOutputApart(FieldSidecarPath(out), what + "'s sidecar", inputs, what);
}

namespace {

// The 3DGS columns a field file must have; returns the SH degree its f_rest_* columns give.
int CheckFieldColumns(const fs::path& path, const io::PlyData& ply) {
  CCGS_CHECK_INPUT(ply.Has("vertex"), path.string() << ": no 'vertex' element, not a Gaussian splat PLY");
  const io::PlyElement& vertex = ply.Element("vertex");
  for (const char* required : {"x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1",
                               "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    CCGS_CHECK_INPUT(vertex.Has(required), path.string() << ": column '" << required
                                                         << "' is missing, not a 3DGS splat PLY");
  }
  CheckNoGap(vertex, "f_rest_", path);
  CheckNoGap(vertex, "obj_dc_", path);
  const int rest = CountColumns(vertex, "f_rest_");
  int degree = -1;
  for (int d = 0; d <= 3; ++d) {
    if (rest == 3 * (sdk::ShCoefficientCount(d) - 1)) degree = d;
  }
  CCGS_CHECK_INPUT(degree >= 0, path.string() << ": " << rest
                                              << " f_rest_* columns; expected 0, 9, 24 or 45 (SH degree 0..3)");
  return degree;
}

}  // namespace

void CheckFieldPlyHeader(const fs::path& path) { CheckFieldColumns(path, io::ReadPlyHeader(path)); }

sdk::GaussianField ReadFieldPly(const fs::path& path, FieldMetadata* metadata, const FieldReadOptions& options) {
  // A writer killed while replacing the field and its sidecar left a journal: finish its commit,
  // so the pair read is the new one (without it the old pair is intact).
  core::CompleteFileSet(FieldJournalPath(path));
  const io::PlyData ply = io::ReadPly(path);
  const int degree = CheckFieldColumns(path, ply);
  const io::PlyElement& vertex = ply.Element("vertex");
  const std::size_t n = vertex.rows();
  sdk::GaussianField field;
  field.sh_degree = degree;
  const int k = field.sh_coefficients();
  const std::size_t sh_per = static_cast<std::size_t>(k) * 3;
  // Scatters a column into component c of a [n * per] array.
  auto scatter = [&](const std::string& name, std::vector<float>& to, std::size_t per, std::size_t c) {
    const io::PlyProperty& property = vertex.Property(name);
    std::vector<float> converted;
    if (property.type() != io::PlyType::kFloat32 || property.is_list) converted = vertex.GetFloat(name);
    const std::vector<float>& values = converted.empty() ? vertex.Get<float>(name) : converted;
    CCGS_CHECK_INPUT(values.size() == n, path.string() << ": column '" << name << "' has " << values.size()
                                                       << " values for " << n << " rows");
    for (std::size_t r = 0; r < n; ++r) to[r * per + c] = values[r];
  };
  field.means.resize(n * 3);
  field.log_scales.resize(n * 3);
  field.rotations.resize(n * 4);
  field.opacity_logits.resize(n);
  field.sh.resize(n * sh_per);
  static const char* kXyz[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) scatter(kXyz[a], field.means, 3, a);
  for (int c = 0; c < 3; ++c) scatter(Name("f_dc_", c), field.sh, sh_per, c);
  for (int c = 0; c < 3; ++c) {
    for (int j = 1; j < k; ++j) scatter(Name("f_rest_", c * (k - 1) + (j - 1)), field.sh, sh_per, static_cast<std::size_t>(j) * 3 + c);
  }
  scatter("opacity", field.opacity_logits, 1, 0);
  for (int a = 0; a < 3; ++a) scatter(Name("scale_", a), field.log_scales, 3, a);
  for (int a = 0; a < 4; ++a) scatter(Name("rot_", a), field.rotations, 4, a);
  if (vertex.Has("label")) {
    field.labels = vertex.GetInt("label");
    for (std::size_t r = 0; r < n; ++r) {
      CCGS_CHECK_INPUT(field.labels[r] >= 0, path.string() << ": Gaussian " << r << " has negative label " << field.labels[r]);
    }
  } else {
    CCGS_WARN(path.string() << ": no 'label' column; every Gaussian is read as unlabelled");
    field.labels.assign(n, sdk::kNoObject);
  }
  const int id_dim = CountColumns(vertex, "obj_dc_");
  if (id_dim > 0) {
    field.identity_dim = id_dim;
    field.identity.resize(n * id_dim);
    for (int d = 0; d < id_dim; ++d) scatter(Name("obj_dc_", d), field.identity, id_dim, d);
  }

  const fs::path sidecar_path = FieldSidecarPath(path);
  if (fs::exists(sidecar_path)) {
    io::CheckRegularFile(sidecar_path);
    std::ifstream in(sidecar_path);
    json doc;
    try {
      doc = json::parse(in);
      CCGS_CHECK_INPUT(doc.value("format", "") == "ccgs-field", sidecar_path.string() << ": 'format' is not \"ccgs-field\"");
      const int dim = doc.at("identity_dim").get<int>();
      CCGS_CHECK_INPUT(id_dim == 0 || dim == id_dim, sidecar_path.string() << ": identity_dim " << dim << " but "
                                                                           << path.string() << " has " << id_dim
                                                                           << " obj_dc_* columns");
      field.identity_dim = dim;
      if (doc.contains("ply")) {
        // The sidecar belongs to one PLY; beside another (a mixed pair) it would attach the wrong
        // classifier or names.
        const core::FileDigest expected{doc["ply"].at("bytes").get<std::uint64_t>(),
                                        doc["ply"].at("checksum").get<std::string>()};
        CCGS_CHECK_INPUT(core::DigestFile(path) == expected,
                         sidecar_path.string() << ": was written for another version of " << path.filename().string()
                                               << " (its recorded size and checksum differ); restore the pair the "
                                                  "two were written as, or remove the sidecar");
      }
      if (doc.contains("classifier")) {
        const json& c = doc["classifier"];
        field.class_labels = c.at("class_labels").get<std::vector<sdk::label_t>>();
        field.classifier_bias = c.at("bias").get<std::vector<float>>();
        for (const json& w : c.at("weights")) {
          const auto row = w.get<std::vector<float>>();
          CCGS_CHECK_INPUT(static_cast<int>(row.size()) == dim, sidecar_path.string() << ": a classifier row has "
                                                                                      << row.size() << " weights, identity_dim is " << dim);
          field.classifier_weights.insert(field.classifier_weights.end(), row.begin(), row.end());
        }
      }
      for (const char* table : {"class_names", "object_names"}) {
        if (!metadata || !doc.contains(table)) continue;
        auto& names = std::string(table) == "class_names" ? metadata->class_names : metadata->object_names;
        for (const auto& [key, value] : doc[table].items()) {
          sdk::label_t id = -1;
          const auto [end, ec] = std::from_chars(key.data(), key.data() + key.size(), id);
          CCGS_CHECK_INPUT(ec == std::errc() && end == key.data() + key.size() && id >= 0,
                           sidecar_path.string() << ": '" << table << "' key '" << key << "' is not an object id");
          names[id] = value.get<std::string>();
        }
      }
      if (metadata && doc.contains("up")) {
        const auto up = doc["up"].get<std::vector<double>>();
        CCGS_CHECK_INPUT(up.size() == 3 && std::isfinite(up[0]) && std::isfinite(up[1]) && std::isfinite(up[2]) &&
                             up[0] * up[0] + up[1] * up[1] + up[2] * up[2] > 1e-12,
                         sidecar_path.string() << ": 'up' must be three finite numbers, not all zero");
        const double n = std::sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2]);
        UpAxis axis;
        axis.up = {up[0] / n, up[1] / n, up[2] / n};
        axis.source = doc.value("up_source", std::string("sidecar"));
        metadata->up = axis;
      }
    } catch (const json::exception& e) {
      // nlohmann's text without its "[json.exception.parse_error.101] " code.
      std::string what = e.what();
      if (const auto end = what.find("] "); what.rfind("[json.exception.", 0) == 0 && end != std::string::npos) {
        what = what.substr(end + 2);
      }
      CCGS_CHECK_INPUT(false, sidecar_path.string() << ": " << what);
    }
  }
  CheckField(field, path.string());
  CheckFinite(field, path, options);
  return field;
}

sdk::GaussianField ReadFieldOrPointCloudPly(const fs::path& path, float point_scale, FieldMetadata* metadata,
                                            const FieldReadOptions& options) {
  core::CompleteFileSet(FieldJournalPath(path));
  CCGS_CHECK_INPUT(fs::exists(path), path.string() << ": no such file");
  const io::PlyData header = io::ReadPlyHeader(path);
  CCGS_CHECK_INPUT(header.Has("vertex"), path.string() << ": no 'vertex' element");
  const io::PlyElement& vertex = header.Element("vertex");
  if (!vertex.Has("f_dc_0") && vertex.Has("x") && vertex.Has("label")) {
    sdk::SegmentedPointCloud cloud = io::ReadSegmentedPointCloudPly(path);
    // Non-finite points are refused (or dropped) before they reach the neighbour search that
    // sizes the Gaussians.
    sdk::SegmentedPointCloud finite;
    std::size_t first_bad = cloud.size();
    for (std::size_t r = 0; r < cloud.size(); ++r) {
      const float* p = &cloud.xyz[r * 3];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        if (first_bad == cloud.size()) first_bad = r;
        continue;
      }
      finite.xyz.insert(finite.xyz.end(), p, p + 3);
      if (!cloud.rgb.empty()) finite.rgb.insert(finite.rgb.end(), &cloud.rgb[r * 3], &cloud.rgb[r * 3] + 3);
      finite.labels.push_back(cloud.labels[r]);
    }
    const std::size_t bad = cloud.size() - finite.size();
    if (bad > 0) {
      CCGS_CHECK_INPUT(options.drop_non_finite, path.string() << ": " << bad << " of " << cloud.size()
                                                              << " points have a NaN or infinite coordinate (first in row "
                                                              << first_bad << "); pass --drop-non-finite to leave them out");
      CCGS_WARN(path.string() << ": left out " << bad << " of " << cloud.size() << " points with a NaN or infinite coordinate");
      cloud = std::move(finite);
    }
    sdk::GaussianField field = FieldFromPointCloud(cloud, point_scale);
    CheckFinite(field, path, options);
    return field;
  }
  return ReadFieldPly(path, metadata, options);
}

}  // namespace ccgs::scene
