// A stand-in for a C library a plugin links statically (zlib, libpng): one function whose answer
// says which copy was called. Built twice: a shared copy the host process loads (version 1) and
// a static archive the plugins link in (version 2).
extern "C" __attribute__((visibility("default"))) int ccgs_test_codec_version() { return CODEC_VERSION; }
