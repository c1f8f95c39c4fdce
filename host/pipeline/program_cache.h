// program_cache.h: building the clraster program for one device, and the on-disk cache of
// compiled binaries that lets a second run skip the compile.
#pragma once

#include <cstdint>
#include <filesystem>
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

// The cache key of a build: a hash of the whole kernel source, the complete build options and the
// device, platform and driver versions, so a changed kernel, option or driver never finds a stale
// binary.
std::string program_cache_key(const std::string& source, const DeviceInfo& device,
                              const std::string& full_options);

// Whether build_program(device, options) would load a cached binary instead of compiling.
bool program_is_cached(const DeviceInfo& device, const std::string& options);

// $CLRASTER_CACHE_DIR, else $XDG_CACHE_HOME/clraster, else ~/.cache/clraster; empty (no cache) when
// none is set. An empty CLRASTER_CACHE_DIR turns the cache off.
std::filesystem::path program_cache_directory();

constexpr const char* kCachedProgramExtension = ".bin";

struct ProgramCacheInfo {
    std::filesystem::path directory;
    size_t entries = 0;  // cached program binaries
    uint64_t bytes = 0;
};
ProgramCacheInfo program_cache_info();
// Removes every cached binary; returns what was there.
ProgramCacheInfo clear_program_cache();

}  // namespace clr
