// report_merge.h: one report for a whole job from the reports of its shares (clraster
// merge-reports): what each Slurm array task, or each `batch --shard` run, wrote with --report.
//
// Every frame of the job appears once, in job order, with the status:
//   "ok"       some report rendered it or found it done (skipped by --resume) and its files exist
//   "failed"   not ok, and some report says it failed (the error of the last such report)
//   "missing"  neither: no report covers it (a task that was cancelled or never ran), or its
//              files are gone
// Reports from several submissions of one job (a first run and its --resume) merge: a frame
// that failed once and rendered later is ok.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batch/batch_job.h"

namespace clr::batch {

struct MergedReport {
    nlohmann::ordered_json report;  // see merge_reports
    size_t ok = 0, failed = 0, missing = 0;
    std::vector<size_t> failed_frames, missing_frames;  // job-frame indices
};

// Reads and checks each report (JSON, the fields batch writes, the same job: frame count and
// outputs) and merges them, in the order given: of two renderings of a frame the later one counts.
// Throws clr::Error naming the report file and the problem.
MergedReport merge_reports(const Job& job, const std::vector<std::filesystem::path>& reports);

// The folder beside a job's outputs that holds its cluster runs' logs and reports: the deepest
// folder containing every output, then "slurm-<job file stem>".
std::filesystem::path job_run_directory(const Job& job);

// The *.json files of a folder, oldest first (merge_reports keeps the last rendering of a frame).
// Throws clr::Error when it is no folder.
std::vector<std::filesystem::path> reports_in(const std::filesystem::path& folder);

// "0-3, 7, 9-12": indices (ascending) as ranges.
std::string index_ranges(const std::vector<size_t>& indices);

}  // namespace clr::batch
