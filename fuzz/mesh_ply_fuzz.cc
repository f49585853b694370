// LoadMesh on arbitrary .ply files: facecap's structure checks, then OpenMesh's reader.
#include "facecap/core/mesh_io.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".ply", facecap::LoadMesh(path))
