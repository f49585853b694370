// The face landmarks reader (face/landmarks.h) on arbitrary .json files.
#include "facecap/face/landmarks.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".json", facecap::face::LoadLandmarks(path))
