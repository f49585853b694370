// Where facecap's bundled files live: one place for every path into assets/ and shaders/.
// The folders are compiled into this one translation unit only (so builds of different checkouts
// share their compiler cache); FACECAP_ASSETS / FACECAP_SHADERS in the environment override them.
#pragma once

#include <string>

namespace facecap {

// The bundled assets folder (assets/ of the source tree), without a trailing slash.
std::string AssetsDirectory();
// `relative` inside the assets folder, e.g. AssetPath("faces/default_face.obj").
std::string AssetPath(const std::string& relative);
// The GLSL shaders folder (shaders/ of the source tree).
std::string ShaderDirectory();
// The source tree's root (for tools and tests that run scripts kept beside the code).
std::string SourceDirectory();

}  // namespace facecap
