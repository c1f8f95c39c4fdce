// output_pattern.h: the file name patterns of batch jobs, and the checks of where they point.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace clr::batch {

// Expands an output pattern; `time` is {time} (format_time), empty for a render without an
// animation. Throws clr::Error for an unknown placeholder, {time} without a time, or a stray brace.
std::string expand_output_pattern(const std::string& pattern, const std::string& scene,
                                  const std::string& camera, int frame, int render,
                                  const std::string& time = std::string());

// {scene} for a synthetic spec: characters a file name should not hold become '-'.
std::string file_name_safe(const std::string& text);

// Why files cannot be created in `dir` (missing directories below an existing one are created
// when the first frame is written), or "" when they can.
std::string directory_problem(const std::filesystem::path& dir);

// Whether every file exists (what --resume skips).
bool all_exist(const std::vector<std::string>& files);

}  // namespace clr::batch
