#include "framework/pipeline/stage_outputs.h"

#include <cstring>

#include "framework/core/check.h"

namespace ccgs::pipeline {
namespace {

constexpr char kMagic[8] = {'C', 'C', 'G', 'S', 'S', 'T', 'G', '\0'};

template <typename T>
void WriteImage(StageWriter& w, const sdk::Image<T>& image) {
  w.I32(image.width);
  w.I32(image.height);
  w.I32(image.channels);
  w.Array(image.pixels);
}

template <typename T>
void ReadImage(StageReader& r, sdk::Image<T>* image) {
  image->width = r.I32();
  image->height = r.I32();
  image->channels = r.I32();
  r.Array(&image->pixels);
}

template <typename T>
void WriteList(StageWriter& w, const std::vector<T>& items) {
  w.U64(items.size());
  for (const T& item : items) Write(w, item);
}

// Each element takes at least `min_bytes` in the file: a corrupt count cannot allocate more
// elements than the file could hold.
template <typename T>
void ReadList(StageReader& r, std::vector<T>* items, std::size_t min_bytes) {
  items->clear();
  items->resize(r.Count(min_bytes));
  for (T& item : *items) Read(r, &item);
}

}  // namespace

void StageWriter::Raw(const void* data, std::size_t size) {
  if (size > 0) bytes_.append(static_cast<const char*>(data), size);
}

void StageWriter::String(std::string_view s) {
  U64(s.size());
  Raw(s.data(), s.size());
}

void StageReader::Corrupt(const std::string& what) const {
  CCGS_THROW(stage_ << " stage: its outputs file is short or corrupt (" << what << ", at byte " << at_ << " of "
                    << bytes_.size() << ")");
}

void StageReader::Raw(void* data, std::size_t size) {
  if (size > left()) Corrupt("needs " + std::to_string(size) + " more bytes");
  if (size > 0) std::memcpy(data, bytes_.data() + at_, size);
  at_ += size;
}

std::uint64_t StageReader::Count(std::size_t min_bytes) {
  const std::uint64_t n = U64();
  if (min_bytes > 0 && n > left() / min_bytes) {
    Corrupt("a count of " + std::to_string(n) + " for " + std::to_string(left()) + " bytes left");
  }
  return n;
}

bool StageReader::Bool() {
  const std::uint8_t v = U8();
  if (v > 1) Corrupt("a flag of " + std::to_string(v));
  return v == 1;
}

std::string StageReader::String() {
  const std::uint64_t n = Count(1);
  std::string s(n, '\0');
  Raw(s.data(), n);
  return s;
}

void StageReader::ExpectEnd() {
  if (left() != 0) Corrupt(std::to_string(left()) + " bytes after the outputs");
}

void Write(StageWriter& w, const sdk::MaskSet& masks) {
  w.I32(masks.frame);
  WriteImage(w, masks.labels);
  w.U64(masks.masks.size());
  for (const sdk::MaskInfo& m : masks.masks) {
    w.I32(m.id);
    w.F32(m.score);
    w.I64(m.area);
  }
}

void Read(StageReader& r, sdk::MaskSet* masks) {
  masks->frame = r.I32();
  ReadImage(r, &masks->labels);
  masks->masks.resize(r.Count(4 + 4 + 8));
  for (sdk::MaskInfo& m : masks->masks) {
    m.id = r.I32();
    m.score = r.F32();
    m.area = r.I64();
  }
}

void Write(StageWriter& w, const sdk::Pointmap& map) {
  w.I32(map.frame);
  w.I32(map.width);
  w.I32(map.height);
  w.Array(map.xyz);
  w.Array(map.confidence);
}

void Read(StageReader& r, sdk::Pointmap* map) {
  map->frame = r.I32();
  map->width = r.I32();
  map->height = r.I32();
  r.Array(&map->xyz);
  r.Array(&map->confidence);
}

void Write(StageWriter& w, const sdk::SegmentedPointCloud& cloud) {
  w.Array(cloud.xyz);
  w.Array(cloud.rgb);
  w.Array(cloud.labels);
}

void Read(StageReader& r, sdk::SegmentedPointCloud* cloud) {
  r.Array(&cloud->xyz);
  r.Array(&cloud->rgb);
  r.Array(&cloud->labels);
}

void Write(StageWriter& w, const sdk::StageSummary& summary) {
  w.String(summary.brief);
  w.U64(summary.figures.size());
  for (const auto& [name, value] : summary.figures) {
    w.String(name);
    w.F64(value);
  }
  w.Bool(summary.stopped_early);
}

void Read(StageReader& r, sdk::StageSummary* summary) {
  summary->brief = r.String();
  summary->figures.resize(r.Count(8 + 8));
  for (auto& [name, value] : summary->figures) {
    name = r.String();
    value = r.F64();
  }
  summary->stopped_early = r.Bool();
}

void Write(StageWriter& w, const sdk::AssociationResult& result) {
  Write(w, result.masks);
  Write(w, result.cloud);
  Write(w, result.summary);
}

void Read(StageReader& r, sdk::AssociationResult* result) {
  Read(r, &result->masks);
  Read(r, &result->cloud);
  Read(r, &result->summary);
}

void Write(StageWriter& w, const sdk::GaussianField& field) {
  w.I32(field.sh_degree);
  w.I32(field.identity_dim);
  w.Array(field.means);
  w.Array(field.log_scales);
  w.Array(field.rotations);
  w.Array(field.opacity_logits);
  w.Array(field.sh);
  w.Array(field.identity);
  w.Array(field.labels);
  w.Array(field.classifier_weights);
  w.Array(field.classifier_bias);
  w.Array(field.class_labels);
}

void Read(StageReader& r, sdk::GaussianField* field) {
  field->sh_degree = r.I32();
  field->identity_dim = r.I32();
  r.Array(&field->means);
  r.Array(&field->log_scales);
  r.Array(&field->rotations);
  r.Array(&field->opacity_logits);
  r.Array(&field->sh);
  r.Array(&field->identity);
  r.Array(&field->labels);
  r.Array(&field->classifier_weights);
  r.Array(&field->classifier_bias);
  r.Array(&field->class_labels);
}

// A mask set is at least its frame, three image sizes and two counts.
void Write(StageWriter& w, const std::vector<sdk::MaskSet>& masks) { WriteList(w, masks); }
void Read(StageReader& r, std::vector<sdk::MaskSet>* masks) { ReadList(r, masks, 4 + 12 + 8 + 8); }
// A pointmap is at least its frame, its size and two counts.
void Write(StageWriter& w, const std::vector<sdk::Pointmap>& maps) { WriteList(w, maps); }
void Read(StageReader& r, std::vector<sdk::Pointmap>* maps) { ReadList(r, maps, 4 + 8 + 8 + 8); }

std::string EncodeStageFile(std::string_view stage, StagePayload kind, std::string_view payload) {
  StageWriter w;
  for (char c : kMagic) w.U8(static_cast<std::uint8_t>(c));
  w.U32(kStageFileVersion);
  w.String(stage);
  w.U8(static_cast<std::uint8_t>(kind));
  w.U64(payload.size());
  std::string file = w.Take();
  file.append(payload);
  return file;
}

std::string_view DecodeStageFile(std::string_view file, std::string_view stage, StagePayload* kind) {
  StageReader r(file, std::string(stage));
  char magic[sizeof kMagic];
  for (char& c : magic) c = static_cast<char>(r.U8());
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0) r.Corrupt("not a stage outputs file");
  const std::uint32_t version = r.U32();
  if (version != kStageFileVersion) {
    r.Corrupt("format version " + std::to_string(version) + ", expected " + std::to_string(kStageFileVersion));
  }
  const std::string written_by = r.String();
  if (written_by != stage) r.Corrupt("written by the " + written_by + " stage");
  const std::uint8_t k = r.U8();
  if (k != static_cast<std::uint8_t>(StagePayload::kOutputs) && k != static_cast<std::uint8_t>(StagePayload::kError)) {
    r.Corrupt("a payload of kind " + std::to_string(k));
  }
  *kind = static_cast<StagePayload>(k);
  const std::uint64_t length = r.U64();
  if (length != r.left()) {
    r.Corrupt("a payload of " + std::to_string(length) + " bytes, with " + std::to_string(r.left()) + " in the file");
  }
  return file.substr(file.size() - length);
}

void LoadStageFile(std::string_view file, const std::string& stage, const std::function<void(StageReader&)>& load) {
  StagePayload kind{};
  const std::string_view payload = DecodeStageFile(file, stage, &kind);
  StageReader r(payload, stage);
  if (kind == StagePayload::kError) {
    const bool input_error = r.Bool();
    const std::string message = r.String();
    r.ExpectEnd();
    if (input_error) throw InputError(message);
    throw Error(message);
  }
  load(r);
  r.ExpectEnd();
}

}  // namespace ccgs::pipeline
