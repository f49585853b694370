// The third-party headers most facecap sources include, precompiled once per build folder
// (CMake's target_precompile_headers, FACECAP_PRECOMPILE_HEADERS): parsing them was half of a
// fresh build's time. Only what every module may use is listed; a source still includes what
// it uses, so the code builds the same with the option off.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
