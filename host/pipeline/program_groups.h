// program_groups.h: which program each kernel file is compiled into. The pipeline is built as one
// program per group of stages, each cached under its own key (its sources, its options, the
// device), so that a scene with new material or shading features recompiles only the shading
// program: vertex, setup, coverage and output are built once per device.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "pipeline/specialization.h"
#include "settings/render_settings.h"

namespace clr {

enum class ProgramGroup { Vertex, Setup, Coverage, Shading, Output };
constexpr size_t kProgramGroupCount = 5;
constexpr std::array<ProgramGroup, kProgramGroupCount> kProgramGroups = {
    ProgramGroup::Vertex, ProgramGroup::Setup, ProgramGroup::Coverage, ProgramGroup::Shading,
    ProgramGroup::Output};

const char* program_group_name(ProgramGroup group);  // "vertex", "setup", ...

// One row of the table in program_groups.cpp: a file of kernels/ and the program it belongs to.
// Shared files (the types header, the edge functions, texture sampling, lighting, surfaces) are
// compiled into every program, before its own files.
struct KernelFileGroup {
    const char* file;
    bool shared;
    ProgramGroup group;  // when !shared
};
const std::vector<KernelFileGroup>& kernel_file_groups();

// The source of one group's program: the shared files, then its own, in the embedded order.
// Throws clr::Error if an embedded kernel file has no row in the table.
const std::string& program_group_source(ProgramGroup group);

// The group a kernel function belongs to: the group of the file that declares it; kernels in
// shared files (sample_texture_points, a test kernel of texture_sampling.cl) go with shading.
ProgramGroup group_of_kernel(const std::string& kernel_name);

// The build options of every group for one load. Only shading is specialised for the scene; the
// other groups read what they need of the scene's features from FrameParams at run time (the
// general build), so their options never change with the scene, except that the vertex program
// compiles in skinning and morphing only for scenes that have them.
struct ProgramOptions {
    std::array<std::string, kProgramGroupCount> of;
    std::string& operator[](ProgramGroup g) { return of[size_t(g)]; }
    const std::string& operator[](ProgramGroup g) const { return of[size_t(g)]; }
};
// `shading_options` is program_options(...) plus the shading width's option; `vertex_options`
// (vertex_program_options) is appended to the vertex program's general options.
ProgramOptions group_options(const std::string& shading_options, const std::string& vertex_options = "");
// The same options for every group (kernel-level tests build one configuration throughout).
ProgramOptions uniform_group_options(const std::string& options);

}  // namespace clr
