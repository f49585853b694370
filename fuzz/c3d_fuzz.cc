// ReadC3d on arbitrary bytes.
#include "facecap/io/c3d_reader.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".c3d", facecap::ReadC3d(path))
