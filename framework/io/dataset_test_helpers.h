// What the dataset tests (dataset_test.cc, dataset_distorted_test.cc, one test program) share: a
// fresh folder per case, the message of an InputError, and an expectation that it names a text.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <utility>

#include "framework/core/check.h"
#include "tests/support/error_of.h"

namespace ccgs::io::test {

// <tmp>/ccgs_dataset_test_<test case>_<name>_<pid>, empty: the case's name keeps the two files'
// folders apart when ctest runs their cases side by side.
inline std::filesystem::path TempDir(const std::string& name) {
  const std::string test_case = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("ccgs_dataset_test_" + test_case + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The message of the InputError `f` throws, "(no error)" when it throws none.
template <typename F>
std::string ErrorOf(F&& f) {
  return ::ccgs::test::ErrorOf<InputError>(std::forward<F>(f), "(no error)");
}

}  // namespace ccgs::io::test

#define EXPECT_MENTIONS(message, text) EXPECT_NE((message).find(text), std::string::npos) << (message)
