// clraster: the command-line renderer. The commands are defined in cli_app.cpp and the files
// beside it, one per command.
#include "cli/cli_common.h"

int main(int argc, char** argv) {
    return cli::run_command_line(argc, argv);
}
