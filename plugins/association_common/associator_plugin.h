// The sdk::Associator adapter both associator plugins share: reads the algorithm's options from
// the plugin options and runs it behind sdk::Guard, so no exception crosses the plugin boundary.
#pragma once

#include "ccgs/sdk/associator.h"
#include "ccgs/sdk/options.h"
#include "ccgs/sdk/plugin.h"

namespace ccgs::association {

// Algorithm has a constructor from its options struct and
// Run(const sdk::AssociationInput&, const sdk::ProgressCallback&, sdk::AssociationResult*).
template <typename Algorithm, auto ReadOptions>
class AssociatorPlugin : public sdk::Associator {
 public:
  explicit AssociatorPlugin(sdk::PluginOptions& options) : algorithm_(ReadOptions(options)) {}
  sdk::Status Associate(const sdk::AssociationInput& input, const sdk::ProgressCallback& progress,
                        sdk::AssociationResult* out) override {
    return sdk::Guard([&] {
      algorithm_.Run(input, progress, out);
      return sdk::Status::Ok();
    });
  }

 private:
  Algorithm algorithm_;
};

}  // namespace ccgs::association
