// report.h: the machine-readable report of a batch run (clraster batch --report).
#pragma once

#include "batch/job.h"
#include "batch/runner.h"
#include "common/json_reader.h"

namespace clr::batch {

json::Json make_report(const Job& job, const RunSummary& summary);

}  // namespace clr::batch
