// shard.cpp: --shard I/N.
#include "batch/shard.h"

#include "common/error.h"

namespace clr::batch {

Shard parse_shard(const std::string& text) {
    const size_t slash = text.find('/');
    Shard shard;
    bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size() &&
              text.find_first_not_of("0123456789/") == std::string::npos &&
              text.find('/', slash + 1) == std::string::npos && slash <= 9 && text.size() - slash - 1 <= 9;
    if (ok) {
        shard.index = std::stoi(text.substr(0, slash));
        shard.count = std::stoi(text.substr(slash + 1));
        ok = shard.count >= 1 && shard.index >= 1 && shard.index <= shard.count;
    }
    if (!ok) throw Error("--shard '" + text + "': expected I/N with 1 <= I <= N, such as 2/4");
    return shard;
}

std::pair<size_t, size_t> shard_range(size_t total, Shard shard) {
    const size_t n = size_t(shard.count), i = size_t(shard.index - 1);
    return {total * i / n, total * (i + 1) / n};
}

}  // namespace clr::batch
