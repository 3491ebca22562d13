// libcraft_recorder.so: the recorder module (src/recorder) linked whole into one shared library;
// this unit only gives the library target a source of its own.
#include "craft/recorder.h"
