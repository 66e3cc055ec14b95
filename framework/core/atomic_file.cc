#include "framework/core/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <atomic>
#include <fstream>
#include <sstream>
#include <system_error>

#include "framework/core/check.h"
#include "framework/core/log.h"

namespace ccgs::core {
namespace fs = std::filesystem;

namespace {

std::uint64_t Mix(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  x ^= x >> 33;
  return x;
}

// A 64-bit checksum fed in pieces whose sizes are multiples of 8 bytes (the last one excepted).
class Checksum {
 public:
  void Add(const char* data, std::size_t size) {
    std::size_t i = 0;
    for (; i + 8 <= size; i += 8) {
      std::uint64_t w;
      std::memcpy(&w, data + i, 8);
      Word(w);
    }
    if (i < size) {
      std::uint64_t w = 0;
      std::memcpy(&w, data + i, size - i);
      Word(w ^ (std::uint64_t{size - i} << 56));
    }
    bytes_ += size;
  }
  std::string Hex() const {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(Mix(h_ ^ bytes_)));
    return text;
  }

 private:
  void Word(std::uint64_t w) {
    h_ ^= Mix(w);
    h_ = ((h_ << 27) | (h_ >> 37)) * 0x9e3779b97f4a7c15ULL + 0x52dce729ULL;
  }
  std::uint64_t h_ = 0x243f6a8885a308d3ULL;
  std::uint64_t bytes_ = 0;
};

// Unpredictable bits for temporary names.
std::uint64_t RandomBits() {
  std::uint64_t value = 0;
  if (::getrandom(&value, sizeof value, GRND_NONBLOCK) != static_cast<ssize_t>(sizeof value)) {
    value = Mix(static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
                (static_cast<std::uint64_t>(::getpid()) << 32));
  }
  return value;
}

// The permissions a file created by this process gets (0666 less the umask), read without
// changing the umask (umask() would race with other threads creating files).
mode_t FileMode() {
  static const mode_t mode = [] {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind("Umask:", 0) == 0) return static_cast<mode_t>(0666 & ~std::strtol(line.c_str() + 6, nullptr, 8));
    }
    return static_cast<mode_t>(0644);
  }();
  return mode;
}

}  // namespace

fs::path TemporaryPathFor(const fs::path& target) {
  static std::atomic<int> counter{0};
  char random[17];
  std::snprintf(random, sizeof random, "%016llx", static_cast<unsigned long long>(RandomBits()));
  const std::string name = "." + target.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++) + random + target.extension().string();
  return target.parent_path() / name;
}

fs::path CreateTemporaryFor(const fs::path& target) {
  for (int attempt = 0;; ++attempt) {
    const fs::path temporary = TemporaryPathFor(target);
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd >= 0) {
      ::close(fd);
      return temporary;
    }
    CCGS_CHECK(errno == EEXIST && attempt < 16, target.string() << ": cannot create a temporary file "
                                                                << temporary.string() << ": " << std::strerror(errno));
  }
}

FileDigest DigestFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  CCGS_CHECK(fd >= 0, path.string() << ": cannot read: " << std::strerror(errno));
  Checksum checksum;
  std::vector<char> buffer(std::size_t{1} << 20);
  FileDigest digest;
  for (;;) {
    // Fill the buffer completely (the checksum takes whole 8-byte words until the end).
    std::size_t filled = 0;
    while (filled < buffer.size()) {
      const ssize_t n = ::read(fd, buffer.data() + filled, buffer.size() - filled);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        const int error = errno;
        ::close(fd);
        CCGS_THROW(path.string() << ": cannot read: " << std::strerror(error));
      }
      if (n == 0) break;
      filled += static_cast<std::size_t>(n);
    }
    checksum.Add(buffer.data(), filled);
    digest.bytes += filled;
    if (filled < buffer.size()) break;
  }
  ::close(fd);
  digest.checksum = checksum.Hex();
  return digest;
}

std::string ChecksumOf(const std::string& bytes) {
  Checksum checksum;
  checksum.Add(bytes.data(), bytes.size());
  return checksum.Hex();
}

void WriteFileAtomically(const fs::path& target, const std::function<void(const fs::path&)>& write) {
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  CCGS_CHECK_INPUT(fs::is_directory(parent), target.string() << ": output folder " << parent.string()
                                                             << " does not exist");
  const fs::path temporary = CreateTemporaryFor(target);
  try {
    write(temporary);
    CCGS_CHECK(fs::exists(temporary), target.string() << ": the writer produced no file");
    // Created 0600; the finished file gets the permissions any new file of this process gets.
    ::chmod(temporary.c_str(), FileMode());
    std::error_code ec;
    fs::rename(temporary, target, ec);
    CCGS_CHECK(!ec, target.string() << ": cannot move the finished file into place: " << ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

void WriteStreamAtomically(const fs::path& target, const std::function<void(std::ostream&)>& write,
                           bool binary) {
  WriteFileAtomically(target, [&](const fs::path& temporary) {
    std::ofstream out(temporary, binary ? std::ios::binary : std::ios::out);
    CCGS_CHECK_INPUT(out, target.string() << ": cannot open for writing");
    write(out);
    out.flush();
    CCGS_CHECK(out.good(), target.string() << ": write failed (disk full?)");
  });
}

AtomicFileSet::~AtomicFileSet() {
  if (committed_) return;
  std::error_code ignored;
  for (const auto& [temporary, target] : renames_) fs::remove(temporary, ignored);
}

fs::path AtomicFileSet::Stage(const fs::path& target) {
  CCGS_CHECK(target.parent_path() == journal_.parent_path(),
             target.string() << ": a file set lives in one folder (" << journal_.parent_path().string() << ")");
  renames_.emplace_back(CreateTemporaryFor(target), target);
  return renames_.back().first;
}

void AtomicFileSet::Remove(const fs::path& target) { removals_.push_back(target); }

namespace {

constexpr const char* kJournalHeader = "ccgs-file-set 2\n";
constexpr std::size_t kMaxJournalBytes = 1 << 20;

std::string Field(const std::string& name) { return std::to_string(name.size()) + ":" + name; }

// Reads the journal's records: a cursor over "LEN:BYTES" fields and plain words.
class JournalReader {
 public:
  explicit JournalReader(const std::string& text) : text_(text) {}
  bool Literal(const std::string& word) {
    if (text_.compare(at_, word.size(), word) != 0) return false;
    at_ += word.size();
    return true;
  }
  bool Name(std::string* out) {
    std::size_t length = 0;
    const std::size_t begin = at_;
    while (at_ < text_.size() && text_[at_] >= '0' && text_[at_] <= '9' && at_ - begin < 5) {
      length = length * 10 + static_cast<std::size_t>(text_[at_++] - '0');
    }
    if (at_ == begin || !Literal(":") || length > text_.size() - at_) return false;
    *out = text_.substr(at_, length);
    at_ += length;
    return true;
  }
  bool Number(std::uint64_t* out) {
    const std::size_t begin = at_;
    std::uint64_t value = 0;
    while (at_ < text_.size() && text_[at_] >= '0' && text_[at_] <= '9' && at_ - begin < 19) {
      value = value * 10 + static_cast<std::uint64_t>(text_[at_++] - '0');
    }
    *out = value;
    return at_ > begin;
  }
  bool Hex(std::string* out) {
    if (text_.size() - at_ < 16) return false;
    *out = text_.substr(at_, 16);
    at_ += 16;
    return out->find_first_not_of("0123456789abcdef") == std::string::npos;
  }
  std::size_t at() const { return at_; }
  bool AtEnd() const { return at_ == text_.size(); }

 private:
  const std::string& text_;
  std::size_t at_ = 0;
};

// A plain name of a file in the journal's own folder.
bool IsPlainName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos;
}

struct Rename {
  std::string from, to;
  FileDigest digest;
};

struct Journal {
  std::vector<Rename> renames;
  std::vector<std::string> removals;
};

// Parses a journal's text; "" on success, else what is wrong.
std::string ParseJournal(const std::string& text, Journal* journal) {
  JournalReader in(text);
  if (!in.Literal(kJournalHeader)) return "not a ccgs file-set journal of version 2";
  for (;;) {
    if (in.Literal("rename ")) {
      Rename r;
      if (!in.Name(&r.from) || !in.Literal(" ") || !in.Name(&r.to) || !in.Literal(" ") || !in.Number(&r.digest.bytes) ||
          !in.Literal(" ") || !in.Hex(&r.digest.checksum) || !in.Literal("\n")) {
        return "a malformed rename record";
      }
      if (!IsPlainName(r.from) || !IsPlainName(r.to)) return "a name that is not a file of its own folder";
      journal->renames.push_back(std::move(r));
    } else if (in.Literal("remove ")) {
      std::string name;
      if (!in.Name(&name) || !in.Literal("\n")) return "a malformed remove record";
      if (!IsPlainName(name)) return "a name that is not a file of its own folder";
      journal->removals.push_back(std::move(name));
    } else {
      break;
    }
  }
  const std::size_t body = in.at();
  std::string checksum;
  if (!in.Literal("checksum ") || !in.Hex(&checksum) || !in.Literal("\n") || !in.AtEnd()) {
    return "no checksum record at its end (cut short?)";
  }
  if (checksum != ChecksumOf(text.substr(0, body))) return "its checksum does not match its records";
  return "";
}

// Reads a journal that is a regular file of this user (not a link, not over the size limit).
std::string ReadJournal(const fs::path& path, std::string* problem) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    *problem = errno == ELOOP ? "it is a symbolic link" : std::string("it cannot be read: ") + std::strerror(errno);
    return "";
  }
  struct stat st {};
  std::string text;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    *problem = "it is not a regular file";
  } else if (st.st_uid != ::geteuid()) {
    *problem = "it belongs to another user";
  } else if ((st.st_mode & 0077) != 0) {
    *problem = "others may write or read it (ccgs writes journals with mode 0600)";
  } else if (static_cast<std::uint64_t>(st.st_size) > kMaxJournalBytes) {
    *problem = "it is larger than any journal ccgs writes";
  } else {
    text.resize(static_cast<std::size_t>(st.st_size));
    std::size_t got = 0;
    while (got < text.size()) {
      const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
    if (got != text.size()) *problem = "it could not be read whole";
  }
  ::close(fd);
  return text;
}

void SyncFolder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

void SyncFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// Moves a journal that will not be replayed out of the way, keeping it for inspection.
void SetAside(const fs::path& journal, const std::string& problem) {
  const fs::path aside = journal.string() + ".rejected-" + std::to_string(::getpid());
  std::error_code ec;
  fs::rename(journal, aside, ec);
  if (ec) {
    CCGS_WARN(journal.string() << ": a commit journal that was not replayed (" << problem
                               << ") cannot be set aside: " << ec.message() << "; remove it");
    return;
  }
  CCGS_WARN(journal.string() << ": a commit journal was not replayed (" << problem << "); nothing was changed and "
                             << "it was set aside as " << aside.filename().string());
}

}  // namespace

void AtomicFileSet::Commit() {
  std::string records = kJournalHeader;
  for (const auto& [temporary, target] : renames_) {
    CCGS_CHECK(fs::exists(temporary), target.string() << ": the writer produced no file");
    ::chmod(temporary.c_str(), FileMode());
    SyncFile(temporary);
    const FileDigest digest = DigestFile(temporary);
    records += "rename " + Field(temporary.filename().string()) + " " + Field(target.filename().string()) + " " +
               std::to_string(digest.bytes) + " " + digest.checksum + "\n";
  }
  for (const auto& target : removals_) records += "remove " + Field(target.filename().string()) + "\n";
  records += "checksum " + ChecksumOf(records) + "\n";
  // The journal: a private temporary, then renamed into place (it is complete or absent).
  const fs::path temporary = CreateTemporaryFor(journal_);
  {
    std::ofstream out(temporary, std::ios::binary);
    out << records;
    out.flush();
    if (!out.good()) {
      std::error_code ignored;
      fs::remove(temporary, ignored);
      CCGS_THROW(journal_.string() << ": cannot write the commit journal (disk full?)");
    }
  }
  SyncFile(temporary);
  std::error_code ec;
  fs::rename(temporary, journal_, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    CCGS_THROW(journal_.string() << ": cannot write the commit journal: " << ec.message());
  }
  const fs::path dir = journal_.parent_path().empty() ? fs::path(".") : journal_.parent_path();
  SyncFolder(dir);
  committed_ = true;
  // The steps the journal records (a kill from here on is finished by the next reader).
  for (const auto& [from, to] : renames_) {
    fs::rename(from, to, ec);
    CCGS_CHECK(!ec, to.string() << ": cannot move the finished file into place: " << ec.message());
  }
  for (const auto& target : removals_) {
    if (fs::is_regular_file(fs::symlink_status(target, ec))) fs::remove(target, ec);
  }
  SyncFolder(dir);
  fs::remove(journal_, ec);
}

int RemoveStaleTemporaries(const fs::path& target) {
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  const std::string prefix = "." + target.stem().string() + ".tmp-";
  int removed = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    // kill(pid, 0) fails with ESRCH when no such process exists: the writer is gone.
    if (pid <= 0 || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code ignored;
    removed += fs::remove(entry.path(), ignored) ? 1 : 0;
  }
  return removed;
}

void CompleteFileSet(const fs::path& journal) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(journal, ec))) return;
  const fs::path dir = journal.parent_path().empty() ? fs::path(".") : journal.parent_path();
  std::string problem;
  const std::string text = ReadJournal(journal, &problem);
  Journal steps;
  if (problem.empty()) problem = ParseJournal(text, &steps);
  // Every rename must match the files: its temporary with the recorded bytes, or (already moved)
  // its target with them. A journal left over a pair restored by hand matches neither.
  std::vector<bool> pending(steps.renames.size(), false);
  for (std::size_t i = 0; problem.empty() && i < steps.renames.size(); ++i) {
    const Rename& r = steps.renames[i];
    const fs::path from = dir / r.from, to = dir / r.to;
    const fs::file_status status = fs::symlink_status(from, ec);
    if (fs::is_regular_file(status)) {
      if (DigestFile(from) != r.digest) problem = r.from + " does not have the size and checksum it records";
      pending[i] = true;
    } else if (fs::exists(status)) {
      problem = r.from + " is not a regular file";
    } else if (!fs::is_regular_file(fs::symlink_status(to, ec)) || DigestFile(to) != r.digest) {
      problem = r.from + " is gone and " + r.to + " is not the file it became";
    }
  }
  if (!problem.empty()) {
    SetAside(journal, problem);
    return;
  }
  for (std::size_t i = 0; i < steps.renames.size(); ++i) {
    if (!pending[i]) continue;
    fs::rename(dir / steps.renames[i].from, dir / steps.renames[i].to, ec);
    CCGS_CHECK(!ec, (dir / steps.renames[i].to).string() << ": cannot move the finished file into place: "
                                                          << ec.message());
  }
  for (const std::string& name : steps.removals) {
    if (fs::is_regular_file(fs::symlink_status(dir / name, ec))) fs::remove(dir / name, ec);
  }
  SyncFolder(dir);
  fs::remove(journal, ec);
}

void EnsureWritableDirectory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  CCGS_CHECK_INPUT(!ec && fs::is_directory(dir),
                   dir.string() << ": cannot create output folder" << (ec ? ": " + ec.message() : ""));
  CCGS_CHECK_INPUT(::access(dir.c_str(), W_OK) == 0, dir.string() << ": output folder is not writable");
}

}  // namespace ccgs::core
