// Plugins whose descriptors a host must refuse before creating anything: another ABI version,
// another standard library, a newer API, or a factory that throws across the boundary. Their create
// functions abort, so a host that calls one before checking fails the test loudly.
#include <cstdlib>
#include <stdexcept>

#include "ccgs/sdk/plugin.h"

namespace {
void* AbortingCreate(const char* const*, const char* const*, std::size_t, char*, std::size_t) { std::abort(); }
void* ThrowingCreate(const char* const*, const char* const*, std::size_t, char*, std::size_t) {
  throw std::runtime_error("thrown across the boundary");
}
void NoDestroy(void*) {}

CcgsAbiFacts MakeFacts() {
  CcgsAbiFacts facts = CCGS_SDK_ABI_FACTS;
#if MISMATCH == 2
  facts.stdlib = "libc++";
  facts.stdlib_abi = "__1";
#endif
  return facts;
}

CcgsPluginDescriptor MakeMismatched() {
  static const CcgsAbiFacts facts = MakeFacts();
  CcgsPluginDescriptor d{sizeof(CcgsPluginDescriptor), ccgs::sdk::kAbiVersion, ccgs::sdk::kApiVersion, &facts,
                         "segmenter", "org.ccgs.test.mismatched", "1.0.0", "mismatched (test)", nullptr, 0,
                         &AbortingCreate, &NoDestroy};
#if MISMATCH == 1
  d.abi_version = ccgs::sdk::kAbiVersion + 98;
  d.id = "org.ccgs.test.other_abi";
#elif MISMATCH == 2
  d.id = "org.ccgs.test.other_stdlib";
#elif MISMATCH == 3
  d.api_version = ccgs::sdk::kApiVersion + 1;
  d.id = "org.ccgs.test.newer_api";
#elif MISMATCH == 4
  d.create = &ThrowingCreate;
  d.id = "org.ccgs.test.throwing_factory";
#endif
  return d;
}
}  // namespace

extern "C" CCGS_PLUGIN_EXPORT const CcgsPluginDescriptor* CCGS_PLUGIN_ENTRY_POINT() {
  static const CcgsPluginDescriptor descriptor = MakeMismatched();
  return &descriptor;
}
