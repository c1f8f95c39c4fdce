// program_groups.cpp: the table of kernel files and their programs, and each group's options.
#include "pipeline/program_groups.h"

#include <cctype>
#include <cstring>
#include <map>
#include <mutex>

#include "common/error.h"
#include "pipeline/embedded_kernels.h"

namespace clr {

const char* program_group_name(ProgramGroup group) {
    static const char* const names[kProgramGroupCount] = {"vertex", "setup", "coverage", "shading", "output"};
    return names[size_t(group)];
}

// Every file of kernels/ (KERNEL_FILES in CMakeLists.txt) has one row. A new stage file takes the
// group of its stage; a file whose kernels read material or shading options belongs in shading,
// the only group specialised per scene.
const std::vector<KernelFileGroup>& kernel_file_groups() {
    using G = ProgramGroup;
    static const std::vector<KernelFileGroup> table = {
        {"clraster_types.h", true, G::Vertex},
        {"raster_common.cl", true, G::Vertex},
        {"texture_sampling.cl", true, G::Vertex},
        {"lighting.cl", true, G::Vertex},
        {"surface.cl", true, G::Vertex},
        {"vertex_transform.cl", false, G::Vertex},
        {"setup_triangles.cl", false, G::Setup},
        {"setup_attributes.cl", false, G::Setup},
        {"rasterize_lines.cl", false, G::Setup},  // uses setup_triangles.cl's clipping and snapping
        {"rasterize_atomic.cl", false, G::Coverage},
        {"rasterize_binned.cl", false, G::Coverage},
        {"shade_pixels.cl", false, G::Shading},
        {"shade_spans.cl", false, G::Shading},
        {"frame_buffer.cl", false, G::Output},
    };
    return table;
}

namespace {

const KernelFileGroup& row_of(const char* file) {
    for (const KernelFileGroup& row : kernel_file_groups())
        if (std::strcmp(row.file, file) == 0) return row;
    throw Error(std::string("kernel file ") + file +
                " has no program group (add it to the table in host/pipeline/program_groups.cpp)");
}

struct GroupSources {
    std::array<std::string, kProgramGroupCount> source;
    std::map<std::string, ProgramGroup> kernel_group;
};

// The names declared "__kernel void NAME(" in a file's text.
std::vector<std::string> kernel_names_in(const std::string& text) {
    std::vector<std::string> names;
    const std::string marker = "__kernel void ";
    for (size_t at = text.find(marker); at != std::string::npos; at = text.find(marker, at + 1)) {
        size_t begin = at + marker.size(), end = begin;
        while (end < text.size() && (std::isalnum(static_cast<unsigned char>(text[end])) || text[end] == '_'))
            ++end;
        if (end > begin) names.push_back(text.substr(begin, end - begin));
    }
    return names;
}

const GroupSources& group_sources() {
    static GroupSources sources;
    static std::once_flag once;
    std::call_once(once, [] {
        std::string shared;
        std::array<std::string, kProgramGroupCount> own;
        for (const EmbeddedKernel& k : embedded_kernel_sources()) {
            const KernelFileGroup& row = row_of(k.name);
            const std::string text = std::string("/* ---- ") + k.name + " ---- */\n" + k.text + "\n";
            if (row.shared) {
                shared += text;
                for (const std::string& name : kernel_names_in(k.text))
                    sources.kernel_group.emplace(name, ProgramGroup::Shading);
                continue;
            }
            own[size_t(row.group)] += text;
            for (const std::string& name : kernel_names_in(k.text)) sources.kernel_group[name] = row.group;
        }
        for (size_t g = 0; g < kProgramGroupCount; ++g) sources.source[g] = shared + own[g];
    });
    return sources;
}

}  // namespace

const std::string& program_group_source(ProgramGroup group) {
    return group_sources().source[size_t(group)];
}

ProgramGroup group_of_kernel(const std::string& kernel_name) {
    const auto& groups = group_sources().kernel_group;
    auto found = groups.find(kernel_name);
    if (found == groups.end()) throw Error("no kernel file declares the kernel " + kernel_name);
    return found->second;
}

ProgramOptions group_options(const std::string& shading_options, const std::string& vertex_options) {
    ProgramOptions options = uniform_group_options(general_program_options());
    options[ProgramGroup::Shading] = shading_options;
    options[ProgramGroup::Vertex] += vertex_options;
    return options;
}

ProgramOptions uniform_group_options(const std::string& options) {
    ProgramOptions all;
    for (std::string& o : all.of) o = options;
    return all;
}

}  // namespace clr
