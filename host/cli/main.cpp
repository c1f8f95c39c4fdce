// clraster: the command-line renderer. Each command lives in its own file beside this one.
#include <iostream>
#include <string>

#include "cli/cli_common.h"
#include "common/error.h"
#include "pipeline/opencl_device.h"

namespace {

const char* kUsage =
    "usage: clraster <command> [options]\n"
    "\n"
    "commands:\n"
    "  render SCENE -o OUT   render a glTF scene (.gltf/.glb) to an image\n"
    "  batch JOB.json        render every frame of a job file (scenes, cameras, outputs)\n"
    "  merge-reports JOB.json REPORT...  one report of a job from its shards' reports\n"
    "  info SCENE            triangles, meshes, materials, textures, cameras, lights, bounds\n"
    "  devices               OpenCL platforms and devices and what the pipeline needs of them\n"
    "  check-devices SCENE...  render on every device and compare against the first\n"
    "\n"
    "  --help                this text (or 'clraster COMMAND --help')\n"
    "  --version             the version\n";

}  // namespace

int main(int argc, char** argv) {
    try {
        if (argc < 2) {
            std::cerr << kUsage;
            return 2;
        }
        std::string command = argv[1];
        if (command == "--help" || command == "-h" || command == "help") {
            std::cout << kUsage;
            return 0;
        }
        if (command == "--version") {
            std::cout << "clraster " << CLRASTER_VERSION << "\n";
            return 0;
        }
        if (command == "render") return cli::command_render(argc, argv);
        if (command == "batch") return cli::command_batch(argc, argv);
        if (command == "merge-reports") return cli::command_merge_reports(argc, argv);
        if (command == "info") return cli::command_info(argc, argv);
        if (command == "devices") return cli::command_devices(argc, argv);
        if (command == "check-devices") return cli::command_check_devices(argc, argv);
        if (command == "reference-render") return cli::command_reference_render(argc, argv);  // hidden: the oracle
        throw clr::Error("unknown command '" + command + "' (see clraster --help)");
    } catch (const clr::Error& e) {
        std::cerr << "clraster: " << e.what() << "\n";
        return 1;
    } catch (const cl::Error& e) {
        std::cerr << "clraster: " << e.what() << ": " << clr::cl_error_name(e.err()) << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "clraster: " << e.what() << "\n";
        return 1;
    }
}
