// stop_request.cpp: the handler only records the signal; the batch checks it between frames.
#include "batch/stop_request.h"

#include <csignal>

namespace clr::batch {

namespace {

volatile std::sig_atomic_t received_signal = 0;

extern "C" void record_stop_signal(int signal) {
    received_signal = signal;
}

}  // namespace

void install_stop_handlers() {
    std::signal(SIGTERM, record_stop_signal);
    std::signal(SIGINT, record_stop_signal);
}

int stop_signal() {
    return int(received_signal);
}

}  // namespace clr::batch
