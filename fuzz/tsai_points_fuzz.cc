// Tsai calibration point files (calib/tsai.h) on arbitrary text files.
#include "facecap/calib/tsai.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".txt", facecap::calib::LoadTsaiPoints(path))
