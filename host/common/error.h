// error.h: the one exception type the host throws. Its message is one line, "<what>: <problem>",
// naming the file, device or option at fault; the CLI prints it and exits non-zero.
#pragma once

#include <stdexcept>
#include <string>

namespace clr {

struct Error : std::runtime_error {
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace clr
