// program_cache.cpp: a group of the embedded kernel sources built for a device, through the binary
// cache.
#include "pipeline/program_cache.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"

namespace clr {

// FNV-1a, 64 bits: a cache key, not a security boundary.
static uint64_t fnv1a(const std::string& text, uint64_t hash = 1469598103934665603ull) {
    for (unsigned char c : text) hash = (hash ^ c) * 1099511628211ull;
    return hash;
}

std::filesystem::path program_cache_directory() {
    if (const char* dir = std::getenv("CLRASTER_CACHE_DIR")) return dir;
    if (const char* xdg = std::getenv("XDG_CACHE_HOME")) return std::filesystem::path(xdg) / "clraster";
    if (const char* home = std::getenv("HOME")) return std::filesystem::path(home) / ".cache" / "clraster";
    return {};
}

static BuiltProgram build_program_unchecked(const cl::Context& context, const DeviceInfo& device,
                                            ProgramGroup group, const std::string& options);

BuiltProgram build_program(const cl::Context& context, const DeviceInfo& device, ProgramGroup group,
                           const std::string& options) {
    // Every OpenCL failure while building becomes one line naming the call and the device.
    try {
        return build_program_unchecked(context, device, group, options);
    } catch (const cl::Error& e) {
        throw Error("kernel build: " + describe_cl_error(e, device));
    }
}

namespace {

// What the device compiler is given: the caller's options and what the device decides.
std::string full_build_options(const DeviceInfo& device, const std::string& options) {
    std::string full_options = options + " -cl-std=CL1.2";
    if (device.correctly_rounded_divide_sqrt) full_options += " -cl-fp32-correctly-rounded-divide-sqrt";
    if (device.int64_atomics) full_options += " -DCLR_HAVE_INT64_ATOMICS";
    return full_options;
}

// The cache file of a build: named by its group, keyed by the group's whole source, the options
// and the device and driver, so a changed kernel, option or driver never finds a stale binary.
// Empty when caching is off.
std::filesystem::path cache_file(ProgramGroup group, const DeviceInfo& device,
                                 const std::string& full_options) {
    const std::filesystem::path dir = program_cache_directory();
    if (dir.empty()) return {};
    return dir /
           (std::string(program_group_name(group)) + "-" +
            program_cache_key(program_group_source(group), device, full_options) + kCachedProgramExtension);
}

std::filesystem::path note_file(const std::filesystem::path& binary) {
    std::filesystem::path note = binary;
    return note.replace_extension(kCachedProgramNoteExtension);
}

// GROUP-KEY.txt: "options: ..." and "compile_ms: ...", for cache info.
void read_note(const std::filesystem::path& binary, CachedProgram* program) {
    std::ifstream in(note_file(binary));
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("options: ", 0) == 0) program->options = line.substr(9);
        if (line.rfind("compile_ms: ", 0) == 0) program->compile_ms = std::atof(line.c_str() + 12);
    }
}

}  // namespace

std::string program_cache_key(const std::string& source, const DeviceInfo& device,
                              const std::string& full_options) {
    const std::string key_text = source + '\n' + full_options + '\n' + device.platform_name + '\n' +
                                 device.device_name + '\n' + device.device_version + '\n' +
                                 device.driver_version;
    char key[17];
    std::snprintf(key, sizeof key, "%016llx", static_cast<unsigned long long>(fnv1a(key_text)));
    return key;
}

bool program_is_cached(const DeviceInfo& device, ProgramGroup group, const std::string& options) {
    const std::filesystem::path cached = cache_file(group, device, full_build_options(device, options));
    std::error_code ec;
    return !cached.empty() && std::filesystem::exists(cached, ec);
}

ProgramCacheInfo program_cache_info() {
    ProgramCacheInfo info;
    info.directory = program_cache_directory();
    std::error_code ec;
    if (info.directory.empty() || !std::filesystem::is_directory(info.directory, ec)) return info;
    for (const auto& entry : std::filesystem::directory_iterator(info.directory, ec)) {
        if (entry.path().extension() != kCachedProgramExtension || !entry.is_regular_file(ec)) continue;
        ++info.entries;
        CachedProgram program;
        const std::string stem = entry.path().stem().string();
        const size_t dash = stem.rfind('-');
        program.group = dash == std::string::npos ? "?" : stem.substr(0, dash);
        program.key = dash == std::string::npos ? stem : stem.substr(dash + 1);
        program.bytes = entry.file_size(ec);
        read_note(entry.path(), &program);
        info.bytes += program.bytes;
        info.programs.push_back(program);
    }
    // In pipeline order, then by key.
    auto rank = [](const std::string& group) {
        for (ProgramGroup g : kProgramGroups)
            if (group == program_group_name(g)) return int(g);
        return int(kProgramGroupCount);
    };
    std::sort(info.programs.begin(), info.programs.end(),
              [&](const CachedProgram& a, const CachedProgram& b) {
                  return std::make_pair(rank(a.group), a.key) < std::make_pair(rank(b.group), b.key);
              });
    return info;
}

ProgramCacheInfo clear_program_cache() {
    ProgramCacheInfo removed = program_cache_info();
    std::error_code ec;
    if (removed.entries == 0) return removed;
    for (const auto& entry : std::filesystem::directory_iterator(removed.directory, ec))
        if (entry.path().extension() == kCachedProgramExtension ||
            entry.path().extension() == kCachedProgramNoteExtension)
            std::filesystem::remove(entry.path(), ec);
    return removed;
}

static BuiltProgram build_program_unchecked(const cl::Context& context, const DeviceInfo& device,
                                            ProgramGroup group, const std::string& options) {
    auto start = std::chrono::steady_clock::now();
    const std::string& source = program_group_source(group);
    const std::string full_options = full_build_options(device, options);
    const std::filesystem::path cached = cache_file(group, device, full_options);
    const std::filesystem::path dir = cached.parent_path();

    BuiltProgram built;
    std::vector<cl::Device> devices{device.device};
    std::error_code ec;
    if (!cached.empty() && std::filesystem::exists(cached, ec)) {
        std::ifstream in(cached, std::ios::binary);
        std::vector<unsigned char> binary((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
        try {
            cl::Program::Binaries binaries{binary};
            cl::Program program(context, devices, binaries);
            program.build(devices, full_options.c_str());
            built.program = program;
            built.from_cache = true;
        } catch (const cl::Error&) {
            std::filesystem::remove(cached, ec);  // stale or foreign: rebuild from source below
        }
    }
    if (!built.from_cache) {
        cl::Program program(context, source);
        try {
            program.build(devices, full_options.c_str());
        } catch (const cl::Error& e) {
            std::string log;
            try {
                log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device.device);
            } catch (const cl::Error&) {
                log = "(the build log could not be read)";
            }
            throw Error("kernel build (" + std::string(program_group_name(group)) + " program) on " +
                        device.device_name + " failed (" + cl_error_name(e.err()) + "):\n" + log);
        }
        built.program = program;
        if (!cached.empty()) {
            std::vector<std::vector<unsigned char>> binaries = program.getInfo<CL_PROGRAM_BINARIES>();
            std::filesystem::create_directories(dir, ec);
            if (!binaries.empty() && !binaries[0].empty() && !ec) {
                // Atomic, so a concurrent run never reads half a binary; a cache that cannot be
                // written only costs the next run a compile.
                const double compile_ms =
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                        .count();
                try {
                    write_text_atomically(note_file(cached), "options: " + full_options + "\ncompile_ms: " +
                                                                 std::to_string(compile_ms) + "\n");
                    write_text_atomically(cached, std::string(binaries[0].begin(), binaries[0].end()));
                } catch (const Error&) {
                }
            }
        }
    }
    built.build_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return built;
}

}  // namespace clr
