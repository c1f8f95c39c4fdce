// atomic_file.h: write a file so that no reader ever sees it half written: the content goes to a
// hidden temporary file beside the destination (same folder, so the rename cannot cross file
// systems; same extension, so writers that choose a format by extension pick the same one), and
// is renamed into place only once it is complete. On any failure the temporary file is removed.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace clr {

// Calls write(temporary path), then renames the temporary file to `destination`. An exception
// from `write` removes the temporary file and propagates; a failed rename throws Error naming
// `destination` (prefixed by `what`, such as "--report ").
void write_atomically(const std::filesystem::path& destination,
                      const std::function<void(const std::filesystem::path& temporary)>& write,
                      const std::string& what = "");

// Writes `bytes` to `destination` through write_atomically.
void write_text_atomically(const std::filesystem::path& destination, const std::string& bytes,
                           const std::string& what = "");

}  // namespace clr
