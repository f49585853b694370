// ReadMarkerCsv on arbitrary text.
#include "facecap/io/marker_csv.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".csv", facecap::ReadMarkerCsv(path))
