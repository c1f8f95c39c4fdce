// slurm_shard.h: which of a job's frames one share renders: --shard-order (contiguous runs or
// every N-th frame) and --shard slurm (the share of a Slurm job array task, from the variables
// Slurm sets in each task's environment).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "batch/shard.h"

namespace clr::batch {

// contiguous: share I gets the I-th of N runs of consecutive frames (sizes differ by at most one);
// interleaved: frame i goes to share (i mod N) + 1, so a share that never ran leaves gaps of one
// frame in every sequence instead of one long gap.
enum class ShardOrder { Contiguous, Interleaved };

ShardOrder parse_shard_order(const std::string& text);  // throws clr::Error naming the text
const char* shard_order_name(ShardOrder order);

// The job-frame indices (ascending) of `shard` among `total` frames.
std::vector<size_t> shard_frames(size_t total, Shard shard, ShardOrder order);

// A Slurm array's task ids are MIN, MIN + STEP, ..., MAX; task TASK_ID is share
// (TASK_ID - MIN) / STEP + 1 of COUNT. Slurm 22.05 sets SLURM_ARRAY_TASK_{ID,MIN,MAX,STEP,COUNT};
// STEP alone or COUNT alone is enough. An array given as a list that is no arithmetic sequence
// ("1,3,8") has no such share and is refused.
using EnvironmentLookup = std::function<const char*(const char* name)>;

// Throws clr::Error, one line beginning "--shard slurm: ", outside an array task or for an
// inconsistent or irregular array.
Shard shard_from_slurm_array(const EnvironmentLookup& lookup);
Shard shard_from_slurm_environment();  // the process environment

}  // namespace clr::batch
