// The Map step (paper sec. 6.1): which mesh vertex each marker belongs to, and the RBF from the
// neutral markers (head frame) onto those vertices. Select a marker, click its vertex on the face;
// auto-suggest from the layout and accept or fix each proposal; fit the RBF; save/load the setup.
// The markers come from the Track step's neutral (live) or from a marker take (a file or the
// virtual subject) so the step works without cameras.
#pragma once

#include <string>
#include <vector>

#include "facecap/session/jobs.h"

namespace facecap::app {

struct Studio;

// The Map view's own state; the markers, pairs and RBF are the session's mapping.
struct MapStepState {
  std::string take_path_field;
  std::string setup_path_field = "facecap_setup.json";
  int selected = -1;  // the marker a click assigns
  bool show_labels = true;
  session::JobHandle take_job, suggest_job, transfer_job, setup_job;
  std::vector<std::string> names;  // the markers `selected` indexes (a new set selects the first)
};

void DrawMapStep(Studio& studio);
void TickMapStep(Studio& studio);

}  // namespace facecap::app
