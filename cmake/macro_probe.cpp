// What the generated code, the runtime and elsim include, and what a program embedding a
// generated model commonly includes beside it: the macros these define (with the compiler's own,
// in the GNU dialect, NDEBUG set) cannot be names in a model file (generator/names.hpp).
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include <cassert>
#include <cerrno>
#include <cfloat>
#include <climits>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "elsim_model.hpp"
