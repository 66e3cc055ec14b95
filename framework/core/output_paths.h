// Outputs never eat inputs: before a command does any work it checks that no output it is about
// to write (a folder it replaces, a file it renames into place) is one of its inputs, holds one
// or lies inside one. Paths are compared canonically (through symbolic links and `..`) and by
// device + inode of every existing folder on the way (hard links, bind mounts).
//
//   core::CheckOutputApart("out", "output folder", {{config.dataset.path, "the dataset", true},
//                                                   {config.source, "the config", false}});
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace ccgs::core {

struct InputPath {
  std::filesystem::path path;  // as the user gave it (messages name it so)
  std::string what;            // "the dataset", "the field", … for messages
  // A folder input: an output inside it is refused too (a dataset, a mask folder). For a file
  // input (a field, a config) only "is" and "holds" apply.
  bool folder = false;
};

// Throws ccgs::InputError naming `output` when it is, holds or lies inside any existing input, or
// when its name has a control character or is not UTF-8 (a name that cannot be printed or
// journaled reliably). Inputs that do not exist are skipped (their readers report them).
// `what` names the output in messages ("output folder"), which end "choose another <choose>"
// (`what` when empty).
void CheckOutputApart(const std::filesystem::path& output, const std::string& what,
                      const std::vector<InputPath>& inputs, const std::string& choose = "");

// The same check for the name alone (control characters, UTF-8).
void CheckOutputName(const std::filesystem::path& output, const std::string& what);

}  // namespace ccgs::core
