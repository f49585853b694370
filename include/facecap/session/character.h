// A character with its own named blendshapes in the session (issue 13): what Session::LoadCharacter
// opened (io/character_glb.h: a .glb with morph targets, or a neutral OBJ + one OBJ per shape).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "facecap/perform/character.h"
#include "facecap/perform/correspondences.h"

namespace facecap::session {

struct CharacterPart {
  std::shared_ptr<const perform::Character> character;  // null: the face is a plain mesh
  std::string path;                                     // the .glb or the neutral OBJ
  std::vector<std::string> shape_paths;                 // the shape OBJs (empty for a .glb)
  int revision = 0;
  bool loaded() const { return character != nullptr; }
};

// True for a path the Face step's Open should load as a character: a .glb, or an OBJ with a
// "<stem>_shapes" folder beside it (one OBJ per shape, as ICT-FaceKit's expressions are kept).
bool IsCharacterPath(const std::string& path);
// The shape OBJs beside a neutral OBJ ("<stem>_shapes/*.obj"), sorted; empty when there are none.
std::vector<std::string> ShapesBesideNeutral(const std::string& neutral_obj);

// Per marker (layout order), its vertex on the character (-1: unpaired), for perform::BlendshapeSolver.
std::vector<int> CharacterMarkerVertices(const perform::Correspondences& correspondences);

}  // namespace facecap::session
