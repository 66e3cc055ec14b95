// What a stage produces, as bytes: the file through which an isolated stage (stage_isolation.h)
// hands its outputs back to the host. Every field of the SDK types is written, little-endian as
// the machine is (the file never leaves the machine that wrote it, nor outlives the run).
//
// The file: the magic "CCGSSTG\0", the format version (u32), the stage's name (u32 length and its
// bytes), the payload's kind (u8: outputs or error) and length (u64), then the payload. Reading
// checks each of them, and every length inside the payload against the bytes left, so a short or
// corrupt file is a ccgs::Error naming the stage rather than a crash or a huge allocation.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "ccgs/sdk/associator.h"
#include "ccgs/sdk/status.h"
#include "ccgs/sdk/types.h"

namespace ccgs::pipeline {

inline constexpr std::uint32_t kStageFileVersion = 1;

// Appends values to a byte string.
class StageWriter {
 public:
  void U8(std::uint8_t v) { Raw(&v, sizeof v); }
  void U32(std::uint32_t v) { Raw(&v, sizeof v); }
  void U64(std::uint64_t v) { Raw(&v, sizeof v); }
  void I32(std::int32_t v) { Raw(&v, sizeof v); }
  void I64(std::int64_t v) { Raw(&v, sizeof v); }
  void F32(float v) { Raw(&v, sizeof v); }
  void F64(double v) { Raw(&v, sizeof v); }
  void Bool(bool v) { U8(v ? 1 : 0); }
  void String(std::string_view s);
  // A count, then the elements' bytes.
  template <typename T>
  void Array(const std::vector<T>& v) {
    U64(v.size());
    Raw(v.data(), v.size() * sizeof(T));
  }
  const std::string& bytes() const { return bytes_; }
  std::string Take() { return std::move(bytes_); }

 private:
  void Raw(const void* data, std::size_t size);
  std::string bytes_;
};

// Reads values back; anything past the end, or a count larger than the bytes left, throws
// ccgs::Error "<stage> stage: its outputs file is short or corrupt (...)".
class StageReader {
 public:
  StageReader(std::string_view bytes, std::string stage) : bytes_(bytes), stage_(std::move(stage)) {}
  std::uint8_t U8() { return Get<std::uint8_t>(); }
  std::uint32_t U32() { return Get<std::uint32_t>(); }
  std::uint64_t U64() { return Get<std::uint64_t>(); }
  std::int32_t I32() { return Get<std::int32_t>(); }
  std::int64_t I64() { return Get<std::int64_t>(); }
  float F32() { return Get<float>(); }
  double F64() { return Get<double>(); }
  bool Bool();
  std::string String();
  template <typename T>
  void Array(std::vector<T>* v) {
    const std::uint64_t n = Count(sizeof(T));
    v->resize(n);
    Raw(v->data(), n * sizeof(T));
  }
  // A count of elements each at least `min_bytes` long, checked against the bytes left.
  std::uint64_t Count(std::size_t min_bytes);
  std::size_t left() const { return bytes_.size() - at_; }
  // Throws unless every byte was read.
  void ExpectEnd();
  [[noreturn]] void Corrupt(const std::string& what) const;
  const std::string& stage() const { return stage_; }

 private:
  template <typename T>
  T Get() {
    T v;
    Raw(&v, sizeof v);
    return v;
  }
  void Raw(void* data, std::size_t size);
  std::string_view bytes_;
  std::size_t at_ = 0;
  std::string stage_;
};

// One overload per type a stage returns (and the types inside them).
void Write(StageWriter& w, const sdk::MaskSet& masks);
void Write(StageWriter& w, const sdk::Pointmap& map);
void Write(StageWriter& w, const sdk::SegmentedPointCloud& cloud);
void Write(StageWriter& w, const sdk::StageSummary& summary);
void Write(StageWriter& w, const sdk::AssociationResult& result);
void Write(StageWriter& w, const sdk::GaussianField& field);
void Write(StageWriter& w, const std::vector<sdk::MaskSet>& masks);
void Write(StageWriter& w, const std::vector<sdk::Pointmap>& maps);

void Read(StageReader& r, sdk::MaskSet* masks);
void Read(StageReader& r, sdk::Pointmap* map);
void Read(StageReader& r, sdk::SegmentedPointCloud* cloud);
void Read(StageReader& r, sdk::StageSummary* summary);
void Read(StageReader& r, sdk::AssociationResult* result);
void Read(StageReader& r, sdk::GaussianField* field);
void Read(StageReader& r, std::vector<sdk::MaskSet>* masks);
void Read(StageReader& r, std::vector<sdk::Pointmap>* maps);

// The file around a payload, and its check: the payload of the expected kind, or ccgs::Error
// naming the stage (a wrong magic, version, stage, kind or length).
enum class StagePayload : std::uint8_t { kOutputs = 1, kError = 2 };
std::string EncodeStageFile(std::string_view stage, StagePayload kind, std::string_view payload);
// The payload's bytes (a view into `file`); `kind` receives which kind it is.
std::string_view DecodeStageFile(std::string_view file, std::string_view stage, StagePayload* kind);

// What the host does with the file a child wrote: an outputs payload is passed to `load`, which
// must read it to its end; an error payload (a flag for an input error, then the message) is
// rethrown, as ccgs::InputError or ccgs::Error. A short or corrupt file is a ccgs::Error.
void LoadStageFile(std::string_view file, const std::string& stage, const std::function<void(StageReader&)>& load);

}  // namespace ccgs::pipeline
