// Error type and check macros. Library code never exits or aborts: a failed check throws
// ccgs::Error whose message says what is wrong and where (file, field or value at fault).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace ccgs {

// Default visibility even inside a library built with hidden symbols (the host library): a
// catch in the application must see the same type the library throws.
class __attribute__((visibility("default"))) Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad user input (a file, an option): the CLI maps it to a usage-style message.
class __attribute__((visibility("default"))) InputError : public Error {
 public:
  using Error::Error;
};

}  // namespace ccgs

// CCGS_CHECK(width > 0, path << ": width is " << width);
#define CCGS_CHECK(condition, message)               \
  do {                                               \
    if (!(condition)) {                              \
      std::ostringstream ccgs_check_stream_;         \
      ccgs_check_stream_ << message;                 \
      throw ::ccgs::Error(ccgs_check_stream_.str()); \
    }                                                \
  } while (0)

// Same, for problems with what the user gave us (files, options, config).
#define CCGS_CHECK_INPUT(condition, message)              \
  do {                                                    \
    if (!(condition)) {                                   \
      std::ostringstream ccgs_check_stream_;              \
      ccgs_check_stream_ << message;                      \
      throw ::ccgs::InputError(ccgs_check_stream_.str()); \
    }                                                     \
  } while (0)

#define CCGS_THROW(message)                        \
  do {                                             \
    std::ostringstream ccgs_check_stream_;         \
    ccgs_check_stream_ << message;                 \
    throw ::ccgs::Error(ccgs_check_stream_.str()); \
  } while (0)
