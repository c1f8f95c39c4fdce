// program_cache.h: building one of clraster's programs (a group of stages, program_groups.h) for
// one device, and the on-disk cache of compiled binaries that lets a second run skip the compile.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/opencl_device.h"
#include "pipeline/program_groups.h"

namespace clr {

// Builds one group's kernels for one device with the given options. The binary is cached under
// $CLRASTER_CACHE_DIR (default $XDG_CACHE_HOME/clraster or ~/.cache/clraster), keyed by the
// group's sources, the options and the device, so a second run skips the compile. On a compile
// error throws clr::Error with the build log.
struct BuiltProgram {
    cl::Program program;
    bool from_cache = false;
    double build_ms = 0.0;
};
BuiltProgram build_program(const cl::Context& context, const DeviceInfo& device, ProgramGroup group,
                           const std::string& options);

// The cache key of a build: a hash of the whole kernel source, the complete build options and the
// device, platform and driver versions, so a changed kernel, option or driver never finds a stale
// binary.
std::string program_cache_key(const std::string& source, const DeviceInfo& device,
                              const std::string& full_options);

// Whether build_program(device, group, options) would load a cached binary instead of compiling.
bool program_is_cached(const DeviceInfo& device, ProgramGroup group, const std::string& options);

// $CLRASTER_CACHE_DIR, else $XDG_CACHE_HOME/clraster, else ~/.cache/clraster; empty (no cache) when
// none is set. An empty CLRASTER_CACHE_DIR turns the cache off.
std::filesystem::path program_cache_directory();

// An entry is GROUP-KEY.bin, the binary, beside GROUP-KEY.txt: its options and compile time.
constexpr const char* kCachedProgramExtension = ".bin";
constexpr const char* kCachedProgramNoteExtension = ".txt";

struct CachedProgram {
    std::string group;  // program_group_name
    std::string key;
    uint64_t bytes = 0;
    double compile_ms = -1.0;  // the compile that wrote it (-1: not recorded)
    std::string options;
};
struct ProgramCacheInfo {
    std::filesystem::path directory;
    size_t entries = 0;  // cached program binaries
    uint64_t bytes = 0;
    std::vector<CachedProgram> programs;  // by group, then key
};
ProgramCacheInfo program_cache_info();
// Removes every cached binary; returns what was there.
ProgramCacheInfo clear_program_cache();

}  // namespace clr
