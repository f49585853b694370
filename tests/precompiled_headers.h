// The headers most tests include, precompiled once for all test executables (see
// src/precompiled_headers.h). test_paths.h comes first: it is force-included into every test.
#pragma once

#include "test_paths.h"

#include "../src/precompiled_headers.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
