// libcraft_runtime.so: the runtime module (src/runtime) linked whole into one shared library;
// this unit only gives the library target a source of its own.
#include "craft/runtime.h"
