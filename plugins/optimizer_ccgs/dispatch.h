// The back-end dispatch of the optimiser's device ops: CCGS_RUN_ON_CUDA(device, call) runs `call`
// and returns when `device` is a GPU and the CUDA back end is compiled in (CCGS_OPTIM_CUDA), and
// throws naming the device when it is a GPU and the back end is not; on the CPU it falls through
// to the CPU body that follows.
#pragma once

#include "framework/core/check.h"

#if defined(CCGS_OPTIM_CUDA)
#define CCGS_RUN_ON_CUDA(device, call) \
  if ((device).is_cuda()) {            \
    call;                              \
    return;                            \
  }
#else
#define CCGS_RUN_ON_CUDA(device, call) \
  CCGS_CHECK(!(device).is_cuda(), "optimiser: device " << (device).ToString() << " requested but this build has no CUDA back end");
#endif
