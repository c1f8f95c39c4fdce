// The test runner's entry point (Catch2), with the exit code ctest reads as "skipped" when every
// test case that ran was skipped (test_support::SKIP_TEST).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "test_support.h"

namespace {

int test_cases_run = 0, test_cases_skipped = 0;

struct SkipCounter : Catch::TestEventListenerBase {
    using TestEventListenerBase::TestEventListenerBase;
    void testCaseStarting(Catch::TestCaseInfo const&) override {
        test_support::current_test_skipped() = false;
    }
    void testCaseEnded(Catch::TestCaseStats const&) override {
        ++test_cases_run;
        if (test_support::current_test_skipped()) ++test_cases_skipped;
    }
};

}  // namespace

CATCH_REGISTER_LISTENER(SkipCounter)

int main(int argc, char* argv[]) {
    const int status = Catch::Session().run(argc, argv);
    if (status == 0 && test_cases_run > 0 && test_cases_skipped == test_cases_run)
        return test_support::kSkipExitCode;
    return status;
}
