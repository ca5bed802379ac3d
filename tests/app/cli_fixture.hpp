// Helpers for end-to-end tests that run the built `nbv` executable (nbv_test_support).
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "nbv_test/run_nbv.hpp"
#include "nbv_test/temp_dir.hpp"

namespace nbv::testing {

using test::CommandResult;
using test::readText;
using test::runNbv;
using test::spawnNbv;
using test::TempDir;

}  // namespace nbv::testing
