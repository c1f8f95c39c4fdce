// merge_reports_command.cpp: clraster merge-reports JOB.json: one report of a whole job from the
// reports its shares wrote (host/batch/report_merge.h); scripts/slurm-render runs it after a
// Slurm job array.
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "batch/batch_job.h"
#include "batch/report_merge.h"
#include "cli/cli_common.h"
#include "common/atomic_file.h"
#include "common/error.h"

namespace cli {

namespace batch = clr::batch;

namespace {

const char* kMergeHelp =
    "RUN_DIR is the folder beside the job's outputs where scripts/slurm-render keeps logs and reports\n"
    "(the deepest folder holding every output, then slurm-<job file stem>).\n"
    "\n"
    "Every frame of the job appears once, in job order: ok (some report rendered it or found it\n"
    "done, and its files exist), failed (with the error), or missing (in no report: its task was\n"
    "cancelled or never ran). Reports of several submissions (a run and its --resume) merge. The\n"
    "exit status is 1 when any frame failed or is missing, with their job-frame indices listed.";

struct MergeArgs {
    std::vector<std::string> files;  // JOB.json, then the reports
    TextOption reports, output;
    bool print_run_dir = false;
};

int run_merge_reports(const MergeArgs& args) {
    if (args.files.empty()) throw clr::Error("merge-reports: expected JOB.json (see --help)");
    batch::Job job;
    try {
        job = batch::load_job(args.files[0]);
    } catch (const batch::JobError& e) {
        for (const std::string& problem : e.problems) std::cerr << "clraster: " << problem << "\n";
        return 1;
    }
    const std::filesystem::path run_dir = batch::job_run_directory(job);
    if (args.print_run_dir) {
        if (args.files.size() > 1 || args.reports.given() || args.output.given())
            throw clr::Error("merge-reports: --print-run-dir takes only JOB.json");
        std::cout << run_dir.string() << "\n";
        return 0;
    }
    std::vector<std::filesystem::path> reports(args.files.begin() + 1, args.files.end());
    if (args.reports.given()) {
        if (!reports.empty()) throw clr::Error("merge-reports: give report files or --reports DIR, not both");
        reports = batch::reports_in(args.reports.text);
    } else if (reports.empty()) {
        reports = batch::reports_in(run_dir / "reports");
    }
    std::string output = (run_dir / "report.json").string();
    if (args.output.given()) output = args.output.text;

    const batch::MergedReport merged = batch::merge_reports(job, reports);
    clr::write_text_atomically(output, merged.report.dump(2) + "\n", "merge-reports -o ");
    std::cout << "merged " << reports.size() << (reports.size() == 1 ? " report" : " reports") << " of "
              << job.path << ": " << job.frames.size() << " frames: " << merged.ok << " ok, " << merged.failed
              << " failed, " << merged.missing << " missing -> " << output << "\n";
    if (merged.failed)
        std::cerr << "clraster: " << merged.failed
                  << " frames failed: " << batch::index_ranges(merged.failed_frames) << "\n";
    if (merged.missing)
        std::cerr << "clraster: " << merged.missing
                  << " frames missing: " << batch::index_ranges(merged.missing_frames)
                  << " (resubmit with --resume)\n";
    return merged.failed || merged.missing ? 1 : 0;
}

}  // namespace

CommandRun define_merge_reports(CLI::App& command) {
    auto args = std::make_shared<MergeArgs>();
    add_positional(command, "JOB.json", args->files,
                   "the job file, then reports written by 'clraster batch JOB.json --shard ... --report'");
    add_text_option(command, args->reports, "--reports", "DIR",
                    "every *.json in DIR (default: RUN_DIR/reports)");
    add_text_option(command, args->output, "-o,--output", "MERGED.json",
                    "the merged report (default: RUN_DIR/report.json)");
    command.add_flag("--print-run-dir", args->print_run_dir, "print RUN_DIR and exit");
    command.footer(kMergeHelp);
    return [args] { return run_merge_reports(*args); };
}

}  // namespace cli
