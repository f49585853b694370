// The ARKit / Live Link Face CSV reader (io/arkit_csv.h) on arbitrary .csv files.
#include "facecap/io/arkit_csv.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".csv", facecap::io::ReadArkitCsv(path))
