// ARKit channels as Live Link Face writes them (Epic's iPhone app; Unreal, MotionBuilder and
// Maya scripts read this layout): a header
//   Timecode,BlendShapeCount,EyeBlinkLeft,...,TongueOut,HeadYaw,HeadPitch,HeadRoll,
//   LeftEyeYaw,LeftEyePitch,LeftEyeRoll,RightEyeYaw,RightEyePitch,RightEyeRoll
// then one row per frame. Timecode is HH:MM:SS:FF.mmm (FF the frame within the second at the
// take's rate, .mmm its fraction); BlendShapeCount is 61 (the 52 shapes and 9 rotations); head
// angles are radians (perform/head_motion.h: yaw, pitch, roll); eye rotations are 0 (facecap
// does not track the eyes' gaze).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facecap/perform/arkit_channels.h"

namespace facecap::io {

struct ArkitTake {
  double fps = 30.0;                                     // for the timecode's frame field
  std::vector<double> times_s;                           // increasing, from the take's start
  std::vector<perform::ArkitValues> values;              // one per time
  std::vector<Eigen::Vector3d> head_yaw_pitch_roll_rad;  // one per time (empty = zeros)
};

// "HH:MM:SS:FF.mmm" for a time at `fps` frames per second.
std::string LiveLinkTimecode(double time_s, double fps);

// Writes atomically. Throws facecap::Error for mismatched sizes, non-increasing or negative times,
// a non-positive fps, NaN values, or a file that cannot be written.
void WriteArkitCsv(const ArkitTake& take, const std::string& path);

// Reads what WriteArkitCsv (or Live Link Face) wrote: the 52 named columns, matched by name
// whatever their order, and the head angles; times from the timecodes at `fps`. Throws
// facecap::Error naming the file and line for a missing column or a bad number.
ArkitTake ReadArkitCsv(const std::string& path, double fps = 30.0);

}  // namespace facecap::io
