// embedded_kernels.h: the kernel sources compiled into the binary (generated at build time from
// kernels/ by scripts/embed_kernels.cmake), in the order they are concatenated into one program.
#pragma once

#include <vector>

namespace clr {

struct EmbeddedKernel {
    const char* name;  // file name in kernels/
    const char* text;
};

const std::vector<EmbeddedKernel>& embedded_kernel_sources();

}  // namespace clr
