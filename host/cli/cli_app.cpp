// cli_app.cpp: the clraster command line as one CLI11 app: every command a subcommand, help
// generated from the definitions, and every problem reported as one line.
#include <iostream>
#include <sstream>
#include <string>

#include "cli/cli_common.h"
#include "common/error.h"
#include "pipeline/opencl_device.h"

namespace cli {

namespace {

// CLI11's layout with the project's lower-case "usage:" and descriptions wrapped to the
// terminal's customary width, continuation lines under the first.
class HelpFormatter : public CLI::Formatter {
  public:
    HelpFormatter() {
        label("Usage", "usage");
        label("OPTIONS", "options");
        label("SUBCOMMAND", "COMMAND");
        label("Positionals", "arguments");
        column_width(26);
    }

    // "usage: clraster render SCENE [options]": the arguments first, as the README writes them.
    std::string make_usage(const CLI::App* app, std::string name) const override {
        std::string usage = "usage: " + name;
        for (const CLI::Option* opt :
             app->get_options([](const CLI::Option* o) { return o->get_positional(); }))
            usage += " " + opt->get_name(true, false) + (opt->get_expected_max() > 1 ? "..." : "");
        if (!app->get_options([](const CLI::Option* o) { return o->nonpositional(); }).empty())
            usage += " [options]";
        if (!app->get_subcommands([](const CLI::App* sub) { return !sub->get_group().empty(); }).empty())
            usage += " COMMAND";
        return usage + "\n";
    }

    std::string make_option(const CLI::Option* opt, bool is_positional) const override {
        return wrapped("  " + make_option_name(opt, is_positional) + make_option_opts(opt),
                       make_option_desc(opt));
    }

    std::string make_subcommand(const CLI::App* sub) const override {
        return wrapped("  " + sub->get_name(), sub->get_description());
    }

  private:
    static constexpr size_t kLineWidth = 100;

    // `head`, then `text` from column column_width_ on, broken between words.
    std::string wrapped(const std::string& head, const std::string& text) const {
        std::ostringstream out;
        out << head;
        size_t column = head.size();
        if (text.empty()) return out.str() + "\n";
        if (column + 1 >= column_width_) {
            out << "\n";
            column = 0;
        }
        std::istringstream words(text);
        std::string word;
        bool line_started = false;
        while (words >> word) {
            if (line_started && column + 1 + word.size() > kLineWidth) {
                out << "\n";
                column = 0;
                line_started = false;
            }
            if (!line_started) {
                out << std::string(column_width_ - std::min(column, column_width_), ' ');
                column = std::max(column, column_width_);
            } else {
                out << ' ';
                ++column;
            }
            out << word;
            column += word.size();
            line_started = true;
        }
        return out.str() + "\n";
    }
};

// The chosen command, deepest first (cache warm rather than cache).
CLI::App* chosen_command(CLI::App& app) {
    CLI::App* chosen = nullptr;
    for (CLI::App* level = &app;;) {
        std::vector<CLI::App*> selected = level->get_subcommands();
        if (selected.empty()) return chosen;
        chosen = level = selected.front();
    }
}

// "clraster cache warm" for the command at `command`.
std::string command_path(const CLI::App* command) {
    std::string path;
    for (; command; command = command->get_parent())
        path = command->get_name() + (path.empty() ? "" : " " + path);
    return path;
}

// What CLI11 left unparsed, as the one-line error it is.
void check_nothing_left(const CLI::App& command) {
    for (const std::string& arg : command.remaining()) {
        const std::string see = " (see " + command_path(&command) + " --help)";
        if (!command.get_parent())
            throw clr::Error((arg.size() > 1 && arg[0] == '-' ? "unknown option '" : "unknown command '") +
                             arg + "'" + see);
        if (arg.size() > 1 && arg[0] == '-') throw clr::Error("option " + arg + ": unknown" + see);
        throw clr::Error(command.get_name() + ": unexpected argument '" + arg + "'" + see);
    }
}

}  // namespace

std::unique_ptr<CLI::App> make_app(std::map<const CLI::App*, CommandRun>& runs) {
    auto app = std::make_unique<CLI::App>(
        "clraster: a rasterizer whose whole pipeline runs as OpenCL kernels, rendering glTF 2.0 scenes",
        "clraster");
    app->formatter(std::make_shared<HelpFormatter>());
    // Unknown arguments are collected and reported by check_nothing_left, one line each; a
    // repeated option takes its last value. Both are inherited by every command.
    app->allow_extras();
    app->option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast)->group("options");
    app->require_subcommand(0, 1);  // a later word is an argument of the command, never a second one
    app->set_help_flag("-h,--help", "this text (or 'clraster COMMAND --help')");
    app->set_version_flag("--version", std::string("clraster ") + CLRASTER_VERSION, "the version");
    app->footer("'clraster COMMAND --help' describes each command's options.");

    struct Definition {
        const char* name;
        const char* description;
        CommandRun (*define)(CLI::App&);
    };
    const Definition definitions[] = {
        {"render", "render a glTF scene (.gltf/.glb) or a built-in one to an image", define_render},
        {"batch", "render every frame of a job file (scenes, cameras, outputs)", define_batch},
        {"merge-reports", "one report of a job from its shards' reports", define_merge_reports},
        {"info", "triangles, meshes, materials, textures, cameras, lights, bounds", define_info},
        {"devices", "OpenCL platforms and devices and what the pipeline needs of them", define_devices},
        {"check-devices", "render on every device and compare against the first", define_check_devices},
        {"cache", "the compiled-program cache: info, clear, warm", define_cache},
        {"reference-render", "render with the double-precision oracle", define_reference_render},
    };
    for (const Definition& d : definitions) {
        CLI::App* command = app->add_subcommand(d.name, d.description)->group("commands");
        command->set_help_flag("-h,--help", "this text");
        runs[command] = d.define(*command);
    }
    // The oracle's command serves the accuracy scripts; users do not need it in the list.
    app->get_subcommand("reference-render")->group("");
    return app;
}

int run_command_line(int argc, char** argv) {
    std::map<const CLI::App*, CommandRun> runs;
    std::unique_ptr<CLI::App> app = make_app(runs);
    try {
        try {
            app->parse(argc, argv);
        } catch (const CLI::CallForVersion& e) {
            std::cout << e.what() << "\n";
            return 0;
        } catch (const CLI::Success& e) {  // --help
            return app->exit(e);
        } catch (const CLI::ParseError& e) {
            const CLI::App* command = chosen_command(*app);
            std::string what = e.what();
            what = what.substr(0, what.find('\n'));
            throw clr::Error(command ? command->get_name() + ": " + what : what);
        }
        if (app->remaining() == std::vector<std::string>{"help"}) {
            std::cout << app->help();
            return 0;
        }
        check_nothing_left(*app);
        CLI::App* command = chosen_command(*app);
        if (!command) {
            std::cerr << app->help();
            return 2;
        }
        for (const CLI::App* level = command; level; level = level->get_parent()) check_nothing_left(*level);
        // A command's own commands (cache info|clear|warm) are run by the command's run.
        for (const CLI::App* level = command; level; level = level->get_parent()) {
            auto run = runs.find(level);
            if (run != runs.end()) return run->second();
        }
        throw clr::Error("no command to run (see clraster --help)");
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

}  // namespace cli
