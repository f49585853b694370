// LoadMesh on arbitrary .off files: facecap's structure checks, then OpenMesh's reader.
#include "facecap/core/mesh_io.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".off", facecap::LoadMesh(path))
