#include "framework/core/output_paths.h"

#include <sys/stat.h>

#include <cstdio>
#include <optional>
#include <system_error>

#include "framework/core/check.h"

namespace ccgs::core {
namespace fs = std::filesystem;
namespace {

struct Identity {
  dev_t device;
  ino_t inode;
  bool operator==(const Identity&) const = default;
};

std::optional<Identity> IdentityOf(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  return Identity{st.st_dev, st.st_ino};
}

// Absolute, with `.`/`..` and symbolic links of the existing part resolved.
fs::path Canonical(const fs::path& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  if (ec) p = fs::absolute(path).lexically_normal();
  if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

// True when `inner` is `outer` or lies below it (whole components).
bool IsWithin(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

// True when a folder on the way from `path` up to the root (itself included) is `target`.
bool HasAncestor(const fs::path& path, const Identity& target, bool include_self) {
  fs::path p = path;
  bool self = true;
  for (;;) {
    if (!self || include_self) {
      if (const auto id = IdentityOf(p); id && *id == target) return true;
    }
    self = false;
    if (!p.has_parent_path() || p.parent_path() == p) return false;
    p = p.parent_path();
  }
}

bool IsUtf8(const std::string& s);

// The name with control characters (and, in a name that is not UTF-8, every byte above 0x7f)
// written as \xNN, so a message can always be printed.
std::string Printable(const std::string& name) {
  const bool utf8 = IsUtf8(name);
  std::string out;
  for (const unsigned char c : name) {
    if (c < 0x20 || c == 0x7f || (!utf8 && c >= 0x80)) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", c);
      out += escaped;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

bool IsUtf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t extra = 0;
    if (c < 0x80) extra = 0;
    else if (c >= 0xc2 && c <= 0xdf) extra = 1;
    else if ((c & 0xf0) == 0xe0) extra = 2;
    else if (c >= 0xf0 && c <= 0xf4) extra = 3;
    else return false;
    if (i + extra >= s.size() && extra > 0) return false;
    for (std::size_t k = 1; k <= extra; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) & 0xc0) != 0x80) return false;
    }
    i += extra + 1;
  }
  return true;
}

}  // namespace

void CheckOutputName(const fs::path& output, const std::string& what) {
  const std::string name = output.string();
  for (const unsigned char c : name) {
    CCGS_CHECK_INPUT(c >= 0x20 && c != 0x7f, Printable(name) << ": the " << what
                                                             << " name has a control character (a newline, tab or "
                                                                "escape); choose a plain name");
  }
  CCGS_CHECK_INPUT(IsUtf8(name), Printable(name) << ": the " << what << " name is not valid UTF-8; choose another name");
}

void CheckOutputApart(const fs::path& output, const std::string& what, const std::vector<InputPath>& inputs,
                      const std::string& choose) {
  CheckOutputName(output, what);
  const fs::path out = Canonical(output);
  const auto out_id = IdentityOf(out);
  for (const InputPath& input : inputs) {
    if (input.path.empty()) continue;
    std::error_code ec;
    if (!fs::exists(input.path, ec)) continue;
    const fs::path in = Canonical(input.path);
    const auto in_id = IdentityOf(in);
    const std::string named = input.what + " (" + Printable(input.path.string()) + ")";
    const std::string fix = "; choose another " + (choose.empty() ? what : choose);
    CCGS_CHECK_INPUT(!(out == in || (out_id && in_id && *out_id == *in_id)),
                     Printable(output.string()) << ": the " << what << " is " << named << fix);
    CCGS_CHECK_INPUT(!(IsWithin(in, out) || (out_id && HasAncestor(in, *out_id, false))),
                     Printable(output.string()) << ": the " << what << " holds " << named
                                                << ", which writing it would replace"
                                     << fix);
    if (input.folder && in_id) {
      CCGS_CHECK_INPUT(!(IsWithin(out, in) || HasAncestor(out, *in_id, false)),
                       Printable(output.string()) << ": the " << what << " lies inside " << named << fix);
    }
  }
}

}  // namespace ccgs::core
