// SetupFromJson on arbitrary JSON text.
#include "facecap/core/json_file.h"
#include "facecap/perform/setup_file.h"
#include "fuzz_input.h"

FACECAP_FUZZ_TEXT(facecap::perform::SetupFromJson(facecap::ParseJsonText(text, "fuzz"), "fuzz"))
