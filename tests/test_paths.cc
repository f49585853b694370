#include "test_paths.h"

namespace facecap::test {
const char* SourceDir() { return FACECAP_SOURCE_DIR_VALUE; }
const char* SharedDir() { return FACECAP_SHARED_DIR_VALUE; }
const char* FacecapExe() { return FACECAP_EXE_VALUE; }
const char* TestTmp() { return FACECAP_TEST_TMP_VALUE; }
}  // namespace facecap::test
