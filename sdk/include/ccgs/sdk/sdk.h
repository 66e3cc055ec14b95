// Everything a plugin author needs, in one include.
#pragma once

#include "ccgs/sdk/associator.h"
#include "ccgs/sdk/gaussian_optimizer.h"
#include "ccgs/sdk/options.h"
#include "ccgs/sdk/plugin.h"
#include "ccgs/sdk/pointmap_provider.h"
#include "ccgs/sdk/segmenter.h"
#include "ccgs/sdk/status.h"
#include "ccgs/sdk/types.h"
#include "ccgs/sdk/version.h"
