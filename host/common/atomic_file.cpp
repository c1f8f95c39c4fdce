// atomic_file.cpp: write to a temporary sibling, rename into place.
#include "common/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <fstream>

#include "common/error.h"

namespace clr {

namespace fs = std::filesystem;

namespace {

// Unique per process and per call, so concurrent writers (threads or processes) never share one.
fs::path temporary_sibling(const fs::path& destination) {
    static std::atomic<unsigned long> counter{0};
    std::string name = "." + destination.stem().string() + ".tmp" + std::to_string(getpid()) + "-" +
                       std::to_string(counter.fetch_add(1)) + destination.extension().string();
    return destination.parent_path() / name;
}

}  // namespace

void write_atomically(const fs::path& destination, const std::function<void(const fs::path&)>& write,
                      const std::string& what) {
    fs::path temporary = temporary_sibling(destination);
    std::error_code ec;
    try {
        write(temporary);
    } catch (...) {
        fs::remove(temporary, ec);
        throw;
    }
    fs::rename(temporary, destination, ec);
    if (ec) {
        fs::remove(temporary, ec);
        throw Error(what + destination.string() + ": cannot rename the finished file into place");
    }
}

void write_text_atomically(const fs::path& destination, const std::string& bytes, const std::string& what) {
    write_atomically(
        destination,
        [&](const fs::path& temporary) {
            std::ofstream out(temporary, std::ios::binary);
            out.write(bytes.data(), std::streamsize(bytes.size()));
            out.close();
            if (!out) throw Error(what + destination.string() + ": writing failed");
        },
        what);
}

}  // namespace clr
