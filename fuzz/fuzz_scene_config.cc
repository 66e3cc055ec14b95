// Scene config YAML (duplicate keys, types, ranges).
#include "framework/pipeline/scene_config.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ccgs;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::Refusable([&] { pipeline::ParseSceneConfig(text, "scene.yaml", "/base"); });
  return 0;
}
