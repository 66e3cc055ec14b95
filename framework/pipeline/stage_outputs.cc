#include "framework/pipeline/stage_outputs.h"

#include <concepts>
#include <cstring>
#include <type_traits>
#include <utility>

#include "framework/core/check.h"

namespace ccgs::pipeline {
namespace {

constexpr char kMagic[8] = {'C', 'C', 'G', 'S', 'S', 'T', 'G', '\0'};

// Every value the file holds, in both directions: a StageWriter takes it (const), a StageReader
// fills it in.
void Value(StageWriter& w, std::int32_t v) { w.I32(v); }
void Value(StageReader& r, std::int32_t& v) { v = r.I32(); }
void Value(StageWriter& w, std::int64_t v) { w.I64(v); }
void Value(StageReader& r, std::int64_t& v) { v = r.I64(); }
void Value(StageWriter& w, float v) { w.F32(v); }
void Value(StageReader& r, float& v) { v = r.F32(); }
void Value(StageWriter& w, double v) { w.F64(v); }
void Value(StageReader& r, double& v) { v = r.F64(); }
void Value(StageWriter& w, bool v) { w.Bool(v); }
void Value(StageReader& r, bool& v) { v = r.Bool(); }
void Value(StageWriter& w, const std::string& v) { w.String(v); }
void Value(StageReader& r, std::string& v) { v = r.String(); }
template <typename T>
  requires std::is_arithmetic_v<T>
void Value(StageWriter& w, const std::vector<T>& v) {
  w.Array(v);
}
template <typename T>
  requires std::is_arithmetic_v<T>
void Value(StageReader& r, std::vector<T>& v) {
  r.Array(&v);
}

// A list of records: a count, then each record as `fields` gives it (a generic lambda calling
// Fields, written where the record type's Fields is declared). Each record takes at least
// `min_bytes` in the file, so a corrupt count cannot allocate more records than the file holds.
template <typename T, typename RecordFields>
void List(StageWriter& w, const std::vector<T>& items, std::size_t, RecordFields fields) {
  w.U64(items.size());
  for (const T& item : items) fields(w, item);
}
template <typename T, typename RecordFields>
void List(StageReader& r, std::vector<T>& items, std::size_t min_bytes, RecordFields fields) {
  items.clear();
  items.resize(r.Count(min_bytes));
  for (T& item : items) fields(r, item);
}

// One field list per type, in file order, for both directions (M is T or const T).
template <typename M, typename T>
concept Either = std::same_as<std::remove_const_t<M>, T>;

template <typename A, typename M>
  requires Either<M, sdk::LabelImage>
void Fields(A& a, M& image) {
  Value(a, image.width);
  Value(a, image.height);
  Value(a, image.channels);
  Value(a, image.pixels);
}

template <typename A, typename M>
  requires Either<M, sdk::MaskInfo>
void Fields(A& a, M& mask) {
  Value(a, mask.id);
  Value(a, mask.score);
  Value(a, mask.area);
}

template <typename A, typename M>
  requires Either<M, sdk::MaskSet>
void Fields(A& a, M& masks) {
  Value(a, masks.frame);
  Fields(a, masks.labels);
  List(a, masks.masks, 4 + 4 + 8, [](auto& b, auto& mask) { Fields(b, mask); });
}

template <typename A, typename M>
  requires Either<M, sdk::Pointmap>
void Fields(A& a, M& map) {
  Value(a, map.frame);
  Value(a, map.width);
  Value(a, map.height);
  Value(a, map.xyz);
  Value(a, map.confidence);
}

template <typename A, typename M>
  requires Either<M, sdk::SegmentedPointCloud>
void Fields(A& a, M& cloud) {
  Value(a, cloud.xyz);
  Value(a, cloud.rgb);
  Value(a, cloud.labels);
}

template <typename A, typename M>
  requires Either<M, std::pair<std::string, double>>
void Fields(A& a, M& figure) {
  Value(a, figure.first);
  Value(a, figure.second);
}

template <typename A, typename M>
  requires Either<M, sdk::StageSummary>
void Fields(A& a, M& summary) {
  Value(a, summary.brief);
  List(a, summary.figures, 8 + 8, [](auto& b, auto& figure) { Fields(b, figure); });
  Value(a, summary.stopped_early);
}

// A mask set is at least its frame, three image sizes and two counts; a pointmap its frame, its
// size and two counts.
constexpr std::size_t kMinMaskSetBytes = 4 + 12 + 8 + 8;
constexpr std::size_t kMinPointmapBytes = 4 + 8 + 8 + 8;

template <typename A, typename M>
  requires Either<M, sdk::AssociationResult>
void Fields(A& a, M& result) {
  List(a, result.masks, kMinMaskSetBytes, [](auto& b, auto& masks) { Fields(b, masks); });
  Fields(a, result.cloud);
  Fields(a, result.summary);
}

template <typename A, typename M>
  requires Either<M, sdk::GaussianField>
void Fields(A& a, M& field) {
  Value(a, field.sh_degree);
  Value(a, field.identity_dim);
  Value(a, field.means);
  Value(a, field.log_scales);
  Value(a, field.rotations);
  Value(a, field.opacity_logits);
  Value(a, field.sh);
  Value(a, field.identity);
  Value(a, field.labels);
  Value(a, field.classifier_weights);
  Value(a, field.classifier_bias);
  Value(a, field.class_labels);
}

// A stage's list of records (mask sets, pointmaps).
template <typename T>
void Write(StageWriter& w, const std::vector<T>& items, std::size_t min_bytes) {
  List(w, items, min_bytes, [](auto& b, auto& item) { Fields(b, item); });
}
template <typename T>
void Read(StageReader& r, std::vector<T>& items, std::size_t min_bytes) {
  List(r, items, min_bytes, [](auto& b, auto& item) { Fields(b, item); });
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

void Write(StageWriter& w, const sdk::MaskSet& masks) { Fields(w, masks); }
void Write(StageWriter& w, const sdk::Pointmap& map) { Fields(w, map); }
void Write(StageWriter& w, const sdk::SegmentedPointCloud& cloud) { Fields(w, cloud); }
void Write(StageWriter& w, const sdk::StageSummary& summary) { Fields(w, summary); }
void Write(StageWriter& w, const sdk::AssociationResult& result) { Fields(w, result); }
void Write(StageWriter& w, const sdk::GaussianField& field) { Fields(w, field); }
void Write(StageWriter& w, const std::vector<sdk::MaskSet>& masks) { Write(w, masks, kMinMaskSetBytes); }
void Write(StageWriter& w, const std::vector<sdk::Pointmap>& maps) { Write(w, maps, kMinPointmapBytes); }

void Read(StageReader& r, sdk::MaskSet* masks) { Fields(r, *masks); }
void Read(StageReader& r, sdk::Pointmap* map) { Fields(r, *map); }
void Read(StageReader& r, sdk::SegmentedPointCloud* cloud) { Fields(r, *cloud); }
void Read(StageReader& r, sdk::StageSummary* summary) { Fields(r, *summary); }
void Read(StageReader& r, sdk::AssociationResult* result) { Fields(r, *result); }
void Read(StageReader& r, sdk::GaussianField* field) { Fields(r, *field); }
void Read(StageReader& r, std::vector<sdk::MaskSet>* masks) { Read(r, *masks, kMinMaskSetBytes); }
void Read(StageReader& r, std::vector<sdk::Pointmap>* maps) { Read(r, *maps, kMinPointmapBytes); }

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
