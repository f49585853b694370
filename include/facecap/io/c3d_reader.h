// Reads C3D files (the subset facecap writes, and any Intel-order file with 3D points, integer or
// floating point): header, parameter section and point data. Used by tests to check the writer
// against the specification, and to import trajectories.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "facecap/io/marker_trajectories.h"

namespace facecap {

// One parameter as stored: type -1 char, 1 byte, 2 int16, 4 float; dimensions; raw bytes.
struct C3dParameter {
  int type = 0;
  std::vector<int> dims;
  std::vector<uint8_t> data;
  std::string description;

  std::vector<std::string> Strings() const;  // char arrays: one string per column, trailing spaces cut
  double Number(size_t i = 0) const;         // numeric element i; throws facecap::Error if absent
};

struct C3dFile {
  // Header words (1-based in the spec): parameter block, point count, analog channels, first/last
  // frame, max interpolation gap, scale, data start block, analog samples per frame, frame rate.
  int parameter_block = 0, key = 0, point_count = 0, analog_per_frame = 0;
  int first_frame = 0, last_frame = 0, max_gap = 0, data_start_block = 0;
  float header_scale = 0, header_rate = 0;
  int processor_type = 0;  // 84 Intel, 85 DEC, 86 MIPS
  int parameter_blocks = 0;
  std::map<std::string, C3dParameter> parameters;  // "POINT:RATE", ...
  MarkerTrajectories trajectories;                 // residual in |scale| units; -1 gaps
  std::vector<std::vector<int>> camera_masks;      // frames x points
};

// Throws facecap::Error naming the file and what is malformed (wrong key, truncated section ...).
C3dFile ReadC3d(const std::string& path);

}  // namespace facecap
