// Helpers shared by the io tests: small file utilities (the scratch folder and readText/writeText
// are nbv_test_support's).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "nbv_test/temp_dir.hpp"

namespace nbv::test {

/// Cuts a file down to `bytes` bytes.
inline void truncateFile(const std::string& path, std::uintmax_t bytes) {
  std::filesystem::resize_file(path, bytes);
}

}  // namespace nbv::test
