#include "framework/io/input_file.h"

#include <system_error>

#include "framework/core/check.h"

namespace ccgs::io {
namespace fs = std::filesystem;

std::string DescribeFileType(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) {
    return fs::is_symlink(fs::symlink_status(path, ec)) ? "a dangling symbolic link" : "missing";
  }
  switch (status.type()) {
    case fs::file_type::regular: return "";
    case fs::file_type::directory: return "a folder";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::socket: return "a socket";
    default: return "not a plain file";
  }
}

void CheckRegularFile(const fs::path& path) {
  const std::string type = DescribeFileType(path);
  CCGS_CHECK_INPUT(type != "missing", path.string() << ": file not found");
  CCGS_CHECK_INPUT(type.empty(), path.string() << ": is " << type << ", not a regular file");
}

std::uint64_t RegularFileSize(const fs::path& path) {
  CheckRegularFile(path);
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  CCGS_CHECK_INPUT(!ec, path.string() << ": cannot read the file size: " << ec.message());
  return size;
}

std::uint64_t CheckedByteCount(const fs::path& path, const std::string& field, std::uint64_t count,
                               std::uint64_t item_bytes, std::uint64_t available) {
  CCGS_CHECK_INPUT(item_bytes == 0 || count <= available / item_bytes,
                   path.string() << ": truncated: " << field << " needs " << count << " × " << item_bytes
                                 << " bytes, but only " << available << " bytes follow");
  return count * item_bytes;
}

}  // namespace ccgs::io
