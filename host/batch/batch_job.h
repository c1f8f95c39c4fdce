// batch_job.h: batch jobs (`clraster batch JOB.json`), all of them: the job description (job.h),
// the job file format and its checks (job_file.h), output patterns (output_pattern.h), sharding
// (shard.h), the runner (runner.h) and the report (report.h).
#pragma once

#include "batch/job.h"
#include "batch/job_file.h"
#include "batch/output_pattern.h"
#include "batch/report.h"
#include "batch/runner.h"
#include "batch/shard.h"
