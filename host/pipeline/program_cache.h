// program_cache.h: building the clraster program for one device, and the on-disk cache of
// compiled binaries that lets a second run skip the compile.
#pragma once

#include <string>

#include "pipeline/opencl_device.h"

namespace clr {

// Builds the embedded kernels for one device with the given options. The binary is cached under
// $CLRASTER_CACHE_DIR (default $XDG_CACHE_HOME/clraster or ~/.cache/clraster), keyed by the
// sources, options and device, so a second run skips the compile. On a compile error throws
// clr::Error with the build log.
struct BuiltProgram {
    cl::Program program;
    bool from_cache = false;
    double build_ms = 0.0;
};
BuiltProgram build_program(const cl::Context& context, const DeviceInfo& device, const std::string& options);

}  // namespace clr
