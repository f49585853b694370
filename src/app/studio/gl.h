// OpenGL 3.3 core entry points for the studio (Mesa's libGL exports them; no loader needed).
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>
