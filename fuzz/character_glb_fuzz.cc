// The character reader (io/character_glb.h: a glb's mesh and morph targets) on arbitrary files.
#include "facecap/io/character_glb.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".glb", facecap::io::LoadCharacterGlb(path))
