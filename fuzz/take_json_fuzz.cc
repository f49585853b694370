// TakeMetadataFromJson (a take's take.json) on arbitrary JSON text.
#include "facecap/capture/take_format.h"
#include "facecap/core/json_file.h"
#include "fuzz_input.h"

FACECAP_FUZZ_TEXT(facecap::TakeMetadataFromJson(facecap::ParseJsonText(text, "fuzz"), "fuzz"))
