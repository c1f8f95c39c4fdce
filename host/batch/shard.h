// shard.h: --shard I/N, the share of a batch job's frames one run renders.
#pragma once

#include <cstddef>
#include <string>
#include <utility>

namespace clr::batch {

// The I-th (1-based) of N contiguous shares of the job's frames, in job order; share sizes differ
// by at most one.
struct Shard {
    int index = 1, count = 1;
};
Shard parse_shard(const std::string& text);                        // throws clr::Error naming the text
std::pair<size_t, size_t> shard_range(size_t total, Shard shard);  // [first, last)

}  // namespace clr::batch
