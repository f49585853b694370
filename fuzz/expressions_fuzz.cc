// The expression library reader (face/expressions.h) on arbitrary .json files.
#include "facecap/face/expressions.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".json", facecap::face::LoadExpressions(path))
