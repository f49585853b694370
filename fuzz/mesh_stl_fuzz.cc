// LoadMesh on arbitrary .stl files: facecap's structure checks, then OpenMesh's reader.
#include "facecap/core/mesh_io.h"
#include "fuzz_input.h"

FACECAP_FUZZ_FILE(".stl", facecap::LoadMesh(path))
