// Helpers for PERSEUS tests (linked only into test executables through perseus_test_main).
#pragma once

#include <cstdint>
#include <string>

#include "perseus/util/random.h"

namespace perseus::testing {

// A seed derived from the running test's full name: every test gets its own fixed stream, so a
// test's result does not depend on which other tests ran before it.
uint64_t TestSeed();
inline Rng TestRng() { return Rng(TestSeed()); }

// A fresh empty directory for the running test, removed again when the test passes.
std::string TempDir();

// The repository root (for committed fixtures).
std::string SourceDir();

}  // namespace perseus::testing
