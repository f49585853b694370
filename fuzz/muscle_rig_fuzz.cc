// The muscle rig JSON reader (face/muscle_rig.h) on arbitrary text.
#include "facecap/face/muscle_rig.h"
#include "fuzz_input.h"

FACECAP_FUZZ_TEXT(facecap::face::MuscleRigFromJsonText(text, "fuzz"))
