// The outputs file of an isolated stage (framework/pipeline/stage_outputs.h), read as the host
// reads it: the file's header names the stage, whose outputs are then read as the runner reads
// them (segment: the mask sets; pointmap: the pointmaps; associate: the association; optimise:
// the field and the stage's summary), or the error payload is rethrown. A refusal is a
// ccgs::Error (ccgs::InputError is one).
#include <string_view>

#include "framework/pipeline/stage_outputs.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ccgs;
  using pipeline::StageReader;
  static const bool quiet = (fuzz::WorkDir(), true);  // silences warnings
  (void)quiet;
  const std::string_view file(reinterpret_cast<const char*>(data), size);
  fuzz::Refusable([&] {
    pipeline::LoadStageFile(file, "segment", [](StageReader& r) {
      std::vector<sdk::MaskSet> masks;
      pipeline::Read(r, &masks);
    });
  });
  fuzz::Refusable([&] {
    pipeline::LoadStageFile(file, "pointmap", [](StageReader& r) {
      std::vector<sdk::Pointmap> maps;
      pipeline::Read(r, &maps);
    });
  });
  fuzz::Refusable([&] {
    pipeline::LoadStageFile(file, "associate", [](StageReader& r) {
      sdk::AssociationResult association;
      pipeline::Read(r, &association);
    });
  });
  fuzz::Refusable([&] {
    pipeline::LoadStageFile(file, "optimise", [](StageReader& r) {
      sdk::GaussianField field;
      sdk::StageSummary summary;
      pipeline::Read(r, &field);
      pipeline::Read(r, &summary);
    });
  });
  return 0;
}
