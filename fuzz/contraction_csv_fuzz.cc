// The curves file reader (io/contraction_csv.h) on arbitrary .csv files.
#include "facecap/io/contraction_csv.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".csv", facecap::io::ReadContractionCsv(path))
