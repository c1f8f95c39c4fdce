// slurm_shard.cpp: share arithmetic for --shard-order and --shard slurm.
#include "batch/slurm_shard.h"

#include <cerrno>
#include <cstdlib>
#include <optional>

#include "common/error.h"

namespace clr::batch {

ShardOrder parse_shard_order(const std::string& text) {
    if (text == "contiguous") return ShardOrder::Contiguous;
    if (text == "interleaved") return ShardOrder::Interleaved;
    throw Error("--shard-order '" + text + "': expected contiguous or interleaved");
}

const char* shard_order_name(ShardOrder order) {
    return order == ShardOrder::Interleaved ? "interleaved" : "contiguous";
}

std::vector<size_t> shard_frames(size_t total, Shard shard, ShardOrder order) {
    std::vector<size_t> frames;
    const size_t n = size_t(shard.count), i = size_t(shard.index - 1);
    if (order == ShardOrder::Interleaved) {
        for (size_t f = i; f < total; f += n) frames.push_back(f);
    } else {
        const auto [first, last] = shard_range(total, shard);
        for (size_t f = first; f < last; ++f) frames.push_back(f);
    }
    return frames;
}

namespace {

// A variable as a non-negative integer; nullopt when unset; throws for anything else.
std::optional<long> integer_variable(const EnvironmentLookup& lookup, const char* name) {
    const char* value = lookup(name);
    if (!value) return std::nullopt;
    const std::string text = value;
    char* end = nullptr;
    errno = 0;
    const long parsed = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || errno != 0 ||
        *end != '\0' || parsed < 0)
        throw Error(std::string("--shard slurm: ") + name + "='" + text + "' is not a non-negative integer");
    return parsed;
}

}  // namespace

Shard shard_from_slurm_array(const EnvironmentLookup& lookup) {
    const std::optional<long> id = integer_variable(lookup, "SLURM_ARRAY_TASK_ID");
    if (!id)
        throw Error(std::string("--shard slurm: SLURM_ARRAY_TASK_ID is not set: not a Slurm array task") +
                    (lookup("SLURM_JOB_ID") ? " (this Slurm job has no --array)" : "") +
                    "; submit with sbatch --array=0-N or scripts/slurm-render");
    const std::optional<long> min = integer_variable(lookup, "SLURM_ARRAY_TASK_MIN");
    const std::optional<long> max = integer_variable(lookup, "SLURM_ARRAY_TASK_MAX");
    const std::optional<long> step_given = integer_variable(lookup, "SLURM_ARRAY_TASK_STEP");
    const std::optional<long> count_given = integer_variable(lookup, "SLURM_ARRAY_TASK_COUNT");
    if (!min || !max) throw Error("--shard slurm: SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_MAX must be set");
    if (!step_given && !count_given)
        throw Error("--shard slurm: neither SLURM_ARRAY_TASK_STEP nor SLURM_ARRAY_TASK_COUNT is set");
    const std::string range = std::to_string(*min) + "-" + std::to_string(*max);
    if (*max < *min) throw Error("--shard slurm: array range " + range + " is empty");
    const long span = *max - *min;

    long step = 0;
    if (step_given) {
        step = *step_given;
        if (step < 1)
            throw Error("--shard slurm: SLURM_ARRAY_TASK_STEP=" + std::to_string(step) + " is not >= 1");
    } else if (*count_given == 1) {
        step = 1;
    } else if (*count_given < 1 || span % (*count_given - 1) != 0) {
        throw Error("--shard slurm: " + std::to_string(*count_given) +
                    " tasks cannot be evenly spaced over " + range +
                    " (give the array as a range, such as 0-7 or 0-14:2)");
    } else {
        step = span / (*count_given - 1);
    }
    // Slurm's MAX is the last task that exists, so a regular array ends exactly on it.
    if (span % step != 0)
        throw Error("--shard slurm: array " + range + ":" + std::to_string(step) + " does not end on a step");
    const long count = span / step + 1;
    if (count_given && *count_given != count)
        throw Error("--shard slurm: the array has " + std::to_string(*count_given) + " tasks, not the " +
                    std::to_string(count) + " of " + range + ":" + std::to_string(step) +
                    ": a list of task ids (such as 1,3,8) has no shares; give a range such as 0-7 or 0-14:2");
    if (*id < *min || *id > *max || (*id - *min) % step != 0)
        throw Error("--shard slurm: task " + std::to_string(*id) + " is not in array " + range + ":" +
                    std::to_string(step));
    if (count > 1000000) throw Error("--shard slurm: array " + range + " has too many tasks");
    Shard shard;
    shard.index = int((*id - *min) / step) + 1;
    shard.count = int(count);
    return shard;
}

Shard shard_from_slurm_environment() {
    return shard_from_slurm_array(
        [](const char* name) { return static_cast<const char*>(std::getenv(name)); });
}

}  // namespace clr::batch
