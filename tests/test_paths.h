// Where the tests find the source tree, shared/, the facecap executable and their scratch space.
// Force-included into every test; the paths themselves are compiled into tests/test_paths.cc
// only, so that the test sources are the same in every checkout (and share the compiler cache).
#pragma once

namespace facecap::test {
const char* SourceDir();   // the source tree's root
const char* SharedDir();   // ../shared beside the checkout (licensed meshes, third-party tools)
const char* FacecapExe();  // the facecap executable under test
const char* TestTmp();     // build/test_tmp: scratch space
}  // namespace facecap::test

#define FACECAP_SOURCE_DIR (::facecap::test::SourceDir())
#define FACECAP_SHARED_DIR (::facecap::test::SharedDir())
#define FACECAP_EXE (::facecap::test::FacecapExe())
#define FACECAP_TEST_TMP (::facecap::test::TestTmp())
