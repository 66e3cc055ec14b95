// The sdk::Associator adapter both associator plugins share: builds the algorithm from its parsed
// options (the algorithm's constructor checks them) and runs it behind sdk::Guard, so no exception
// crosses the plugin boundary.
#pragma once

#include "ccgs/sdk/associator.h"
#include "ccgs/sdk/plugin.h"

namespace ccgs::association {

// Algorithm has a constructor from Options and
// Run(const sdk::AssociationInput&, const sdk::ProgressCallback&, sdk::AssociationResult*).
template <typename Algorithm, typename Options>
class AssociatorPlugin : public sdk::Associator {
 public:
  explicit AssociatorPlugin(const Options& options) : algorithm_(options) {}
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
