#include "framework/cli/command.h"

namespace ccgs::cli {

std::vector<CommandRegistration>& CommandRegistry() {
  static std::vector<CommandRegistration> registry;
  return registry;
}

}  // namespace ccgs::cli
