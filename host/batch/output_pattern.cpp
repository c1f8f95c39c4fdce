// output_pattern.cpp: {scene} {camera} {frame} {frame:0N} {time} {render} patterns and output checks.
#include "batch/output_pattern.h"

#include <unistd.h>

#include <algorithm>

#include "common/error.h"

namespace clr::batch {

namespace fs = std::filesystem;

std::string file_name_safe(const std::string& text) {
    std::string out = text;
    for (char& c : out)
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
              c == '_' || c == '-'))
            c = '-';
    return out;
}

std::string directory_problem(const fs::path& dir) {
    std::error_code ec;
    fs::path probe = dir.empty() ? fs::path(".") : dir;
    while (!fs::exists(probe, ec)) {
        fs::path parent = probe.parent_path();
        probe = parent.empty() ? fs::path(".") : parent;
    }
    if (!fs::is_directory(probe, ec)) return "'" + probe.string() + "' is not a directory";
    if (access(probe.c_str(), W_OK) != 0) return "directory '" + probe.string() + "' is not writable";
    return "";
}

bool all_exist(const std::vector<std::string>& files) {
    std::error_code ec;
    for (const std::string& f : files)
        if (!fs::is_regular_file(f, ec)) return false;
    return true;
}

std::string expand_output_pattern(const std::string& pattern, const std::string& scene,
                                  const std::string& camera, int frame, int render, const std::string& time) {
    std::string out;
    for (size_t i = 0; i < pattern.size(); ++i) {
        const char c = pattern[i];
        if (c == '}') {
            if (i + 1 < pattern.size() && pattern[i + 1] == '}') {
                out += '}';
                ++i;
                continue;
            }
            throw Error("stray '}' (write '}}' for a literal brace)");
        }
        if (c != '{') {
            out += c;
            continue;
        }
        if (i + 1 < pattern.size() && pattern[i + 1] == '{') {
            out += '{';
            ++i;
            continue;
        }
        const size_t close = pattern.find('}', i);
        if (close == std::string::npos) throw Error("unclosed '{' (write '{{' for a literal brace)");
        const std::string name = pattern.substr(i + 1, close - i - 1);
        if (name == "scene") {
            out += scene;
        } else if (name == "camera") {
            out += camera;
        } else if (name == "time") {
            if (time.empty()) throw Error("'{time}' needs an \"animation\" (the render is at rest)");
            out += time;
        } else if (name == "render") {
            out += std::to_string(render);
        } else if (name == "frame") {
            out += std::to_string(frame);
        } else if (name.rfind("frame:", 0) == 0) {
            const std::string width_text = name.substr(6);
            bool ok = width_text.size() >= 2 && width_text.size() <= 3 && width_text[0] == '0';
            for (size_t k = 1; ok && k < width_text.size(); ++k)
                ok = width_text[k] >= '0' && width_text[k] <= '9';
            const int width = ok ? std::stoi(width_text.substr(1)) : 0;
            if (!ok || width < 1 || width > 20)
                throw Error("'{" + name + "}': expected {frame:0N}, zero-padded to N digits (1 to 20)");
            std::string digits = std::to_string(frame);
            out += std::string(size_t(std::max(0, width - int(digits.size()))), '0') + digits;
        } else {
            throw Error("unknown placeholder '{" + name +
                        "}' (expected {scene}, {camera}, {frame}, {frame:0N}, {time} or {render})");
        }
        i = close;
    }
    return out;
}

}  // namespace clr::batch
