// What the host library exports. It is built with hidden symbols (-fvisibility=hidden), so only
// the classes marked CCGS_HOST_API are part of its binary interface; everything else stays inside.
#pragma once

#if defined(_WIN32)
#define CCGS_HOST_API __declspec(dllexport)
#else
#define CCGS_HOST_API __attribute__((visibility("default")))
#endif
