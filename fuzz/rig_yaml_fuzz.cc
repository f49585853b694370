// LoadRig (OpenCV FileStorage YAML) on arbitrary text.
#include "facecap/calib/rig_file.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".yml", facecap::calib::LoadRig(path))
