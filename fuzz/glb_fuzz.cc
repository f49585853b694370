// ReadAnimatedGlb (tinygltf's binary glTF reader and facecap's checks) on arbitrary bytes.
#include "facecap/io/gltf_export.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".glb", facecap::io::ReadAnimatedGlb(path))
