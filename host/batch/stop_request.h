// stop_request.h: SIGTERM and SIGINT (what Slurm sends a cancelled or timed-out task, and Ctrl-C)
// ask a batch to stop after the frame it is writing, so a stopped task never leaves a partial or
// temporary image and --resume later renders exactly what is missing.
#pragma once

namespace clr::batch {

void install_stop_handlers();  // replaces the handlers of SIGTERM and SIGINT
int stop_signal();             // the signal received since, or 0

}  // namespace clr::batch
