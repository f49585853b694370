// ColourPredicate::FromJson on arbitrary JSON text.
#include "facecap/core/json_file.h"
#include "facecap/tracking/colour_predicate.h"
#include "fuzz_input.h"

FACECAP_FUZZ_TEXT(facecap::ColourPredicate::FromJson(facecap::ParseJsonText(text, "fuzz"), "fuzz"))
