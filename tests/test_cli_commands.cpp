// The CLI11 definitions of the clraster commands: generated help lists every option, the output
// and program options reach what they set, and `cache info|clear|warm` keep their counts.
#include <OpenImageIO/imageio.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "cli/cli_common.h"
#include "common/json_reader.h"
#include "settings/render_settings.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

using Json = clr::json::Json;
using test_support::CliRun;
using test_support::run_cli;
using test_support::run_cli_with_env;
using test_support::TempDir;

const std::string kBox = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Box/Box.gltf";

std::string quoted(const std::string& s) {
    return "'" + s + "'";
}

size_t line_count(const std::string& s) {
    return size_t(std::count(s.begin(), s.end(), '\n'));
}

// Every command of the app, with its path below clraster ("cache warm").
void collect_commands(const CLI::App* app, const std::string& path,
                      std::vector<std::pair<std::string, const CLI::App*>>& out) {
    for (const CLI::App* sub : app->get_subcommands([](const CLI::App*) { return true; })) {
        const std::string sub_path = path.empty() ? sub->get_name() : path + " " + sub->get_name();
        out.emplace_back(sub_path, sub);
        collect_commands(sub, sub_path, out);
    }
}

std::vector<uint8_t> png_pixels(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<uint8_t> pixels(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    REQUIRE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, pixels.data()));
    return pixels;
}

std::string cache_env(const TempDir& cache) {
    return "CLRASTER_CACHE_DIR=" + quoted(cache.path.string());
}

}  // namespace

TEST_CASE("every command's --help lists every option of its definition", "[cli][help]") {
    std::map<const CLI::App*, cli::CommandRun> runs;
    std::unique_ptr<CLI::App> app = cli::make_app(runs);
    std::vector<std::pair<std::string, const CLI::App*>> commands;
    collect_commands(app.get(), "", commands);
    REQUIRE(commands.size() >= 11);  // 8 commands and cache's info, clear, warm
    commands.emplace_back("", app.get());
    for (const auto& [path, command] : commands) {
        CliRun help = run_cli(path + " --help");
        INFO("clraster " << path << " --help\n" << help.out << help.err);
        CHECK(help.status == 0);
        CHECK(help.err.empty());
        CHECK(help.out.find("usage: clraster" + (path.empty() ? "" : " " + path)) != std::string::npos);
        for (const CLI::Option* option : command->get_options()) {
            for (const std::string& name : option->get_lnames())
                CHECK_THAT(help.out, Catch::Contains("--" + name));
            for (const std::string& name : option->get_snames())
                CHECK_THAT(help.out, Catch::Contains("-" + name));
            if (option->get_positional())
                CHECK_THAT(help.out, Catch::Contains(option->get_name(true, false)));
            CHECK_THAT(help.out, Catch::Contains(option->get_description().substr(0, 20)));
        }
        for (const CLI::App* sub : command->get_subcommands([](const CLI::App*) { return true; })) {
            // The oracle's command is hidden from the list; every other one is listed.
            if (sub->get_name() == "reference-render")
                CHECK_THAT(help.out, !Catch::Contains("reference-render"));
            else
                CHECK_THAT(help.out, Catch::Contains("  " + sub->get_name() + " "));
        }
    }
    // The render options come from the settings table: all of them on render, with their forms.
    CliRun render = run_cli("render --help");
    for (const clr::SettingOption& option : clr::setting_options())
        CHECK_THAT(render.out, Catch::Contains("--" + option.name + " " + option.value_form));
    CHECK_THAT(render.out, Catch::Contains("render passes (--aov)"));  // the explanatory footer
    CliRun reference = run_cli("reference-render --help");
    CHECK_THAT(reference.out, Catch::Contains("--samples 1|4|16|64"));
    CHECK_THAT(reference.out, !Catch::Contains("--coverage"));
}

TEST_CASE("CLI option errors: one line naming the option, exit 1, nothing written", "[cli][errors]") {
    TempDir dir;
    const std::string out = dir.file("never.png"), exr = dir.file("never.exr");
    {
        std::ofstream(dir / "job.json")
            << "{\"renders\": [{\"scene\": \"" << kBox
            << "\", \"width\": 8, \"height\": 8, \"output\": \"out/{frame}.png\"}]}";
    }
    const std::string job = quoted(dir.file("job.json"));
    struct Case {
        std::string args, must_mention;
    };
    const std::vector<Case> cases = {
        {"render " + quoted(kBox) + " -o " + quoted(out) + " --no-such-option", "--no-such-option"},
        {"render " + quoted(kBox) + " -o " + quoted(out) + " extra.gltf", "extra.gltf"},
        {"render " + quoted(kBox) + " -o", "--output"},
        {"render " + quoted(kBox) + " -o " + quoted(out) + " --png-compression 10",
         "--png-compression '10': expected an integer from 0 to 9"},
        {"render " + quoted(kBox) + " -o " + quoted(exr) + " --exr-compression lzma",
         "--exr-compression 'lzma': expected"},
        {"render " + quoted(kBox) + " -o " + quoted(out) + " --shading-width 4", "--shading-width '4'"},
        {"render " + quoted(kBox) + " -o " + quoted(out) + " --stats yaml", "--stats 'yaml'"},
        {"batch " + job + " --writers 0", "--writers '0'"},
        {"batch " + job + " --png-compression x", "--png-compression 'x'"},
        {"batch " + job + " --exr-compression fast", "--exr-compression 'fast'"},
        {"batch " + job + " --resume --bogus", "--bogus"},
        {"cache", "expected info, clear or warm"},
        {"cache purge", "purge"},
        {"--no-such-flag", "--no-such-flag"},
    };
    for (const Case& c : cases) {
        CliRun r = run_cli(c.args);
        INFO("clraster " << c.args << "\nstderr: " << r.err);
        CHECK(r.status == 1);
        CHECK(line_count(r.err) == 1);
        CHECK(r.err.rfind("clraster: ", 0) == 0);
        CHECK_THAT(r.err, Catch::Contains(c.must_mention));
    }
    CHECK_FALSE(fs::exists(out));
    CHECK_FALSE(fs::exists(exr));
    CHECK_FALSE(fs::exists(dir / "out"));
}

TEST_CASE("render --png-compression and --exr-compression change the files, not the pixels",
          "[cli][output]") {
    TempDir dir;
    const std::string scene = quoted(kBox) + " --width 96 --height 64 --light headlight";
    REQUIRE(run_cli("render " + scene + " -o " + quoted(dir.file("stored.png")) + " --png-compression 0")
                .status == 0);
    REQUIRE(
        run_cli("render " + scene + " -o " + quoted(dir.file("small.png")) + " --png-compression 9").status ==
        0);
    CHECK(fs::file_size(dir / "stored.png") > fs::file_size(dir / "small.png"));
    CHECK(png_pixels(dir.file("stored.png")) == png_pixels(dir.file("small.png")));
    REQUIRE(run_cli("render " + scene + " -o " + quoted(dir.file("none.exr")) + " --exr-compression none")
                .status == 0);
    REQUIRE(
        run_cli("render " + scene + " -o " + quoted(dir.file("zip.exr")) + " --exr-compression zip").status ==
        0);
    CHECK(fs::file_size(dir / "none.exr") > fs::file_size(dir / "zip.exr"));
}

TEST_CASE("a single render takes the cached general program rather than compile, with the same pixels",
          "[cli][program]") {
    TempDir cache, dir;
    const std::string env = cache_env(cache);
    const std::string scene = quoted(kBox) + " --width 64 --height 48";
    CliRun general = run_cli_with_env(env, "render " + scene + " -o " + quoted(dir.file("general.png")) +
                                               " --kernels general --stats json");
    INFO(general.err);
    REQUIRE(general.status == 0);
    CHECK(Json::parse(general.out).at("program").get<std::string>() == "general");
    CHECK_FALSE(Json::parse(general.out).at("program_from_cache").get<bool>());

    CliRun plain =
        run_cli_with_env(env, "render " + scene + " -o " + quoted(dir.file("plain.png")) + " --stats json");
    INFO(plain.err);
    REQUIRE(plain.status == 0);
    const Json stats = Json::parse(plain.out);
    CHECK(stats.at("program").get<std::string>() == "general");
    CHECK(stats.at("program_from_cache").get<bool>());
    for (const char* group : {"vertex", "setup", "coverage", "shading", "output"})
        CHECK(stats.at("programs").at(group).at("source").get<std::string>() == "cached");

    // --kernels decides: the specialised program is compiled although the general one is cached.
    CliRun specialised =
        run_cli_with_env(env, "render " + scene + " -o " + quoted(dir.file("specialised.png")) +
                                  " --kernels specialized --stats");
    INFO(specialised.err);
    REQUIRE(specialised.status == 0);
    CHECK_THAT(specialised.out, Catch::Contains("program      specialised, compiled ("));
    // Per program: only shading is specialised, the other four come from the cache.
    CHECK_THAT(specialised.out, Catch::Matches("[\\s\\S]*\\n  shading +compiled +[0-9.]+ ms\\n[\\s\\S]*"));
    for (const char* group : {"vertex", "setup", "coverage", "output"})
        CHECK_THAT(specialised.out, Catch::Matches("[\\s\\S]*\\n  " + std::string(group) +
                                                   " +cached +[0-9.]+ ms\\n[\\s\\S]*"));
    CHECK(png_pixels(dir.file("plain.png")) == png_pixels(dir.file("specialised.png")));
    CHECK(png_pixels(dir.file("general.png")) == png_pixels(dir.file("specialised.png")));
    // Now that the specialisation is cached, a plain render takes it.
    CliRun again =
        run_cli_with_env(env, "render " + scene + " -o " + quoted(dir.file("again.png")) + " --stats");
    CHECK_THAT(again.out, Catch::Contains("program      specialised, cached ("));
}

TEST_CASE("cache info, clear and warm against a fresh cache directory", "[cli][cache]") {
    TempDir cache;
    const std::string env = cache_env(cache);
    auto entries = [&] {
        CliRun info = run_cli_with_env(env, "cache info");
        REQUIRE(info.status == 0);
        CHECK_THAT(info.out, Catch::Contains("directory  " + cache.path.string()));
        const size_t at = info.out.find("entries    ");
        REQUIRE(at != std::string::npos);
        return std::stoul(info.out.substr(at + 11));
    };
    CHECK(entries() == 0);

    // Box (no lights: both light modes need one program), a synthetic scene, and the general one.
    const std::string warm = "cache warm " + quoted(kBox) + " --synthetic sphere:12";
    CliRun first = run_cli_with_env(env, warm);
    INFO(first.out << first.err);
    REQUIRE(first.status == 0);
    CHECK_THAT(first.out, Catch::Contains("(general program)"));
    CHECK_THAT(first.out, Catch::Contains("compiled"));
    CHECK_THAT(first.out, Catch::Contains("total "));
    const size_t warmed = entries();
    CHECK(warmed >= 2);

    CliRun second = run_cli_with_env(env, warm);
    INFO(second.out << second.err);
    REQUIRE(second.status == 0);
    CHECK_THAT(second.out, !Catch::Contains("compiled"));
    // One line per scene and light mode, and the general program's.
    size_t cached_lines = 0;
    for (size_t at = second.out.find(" cached "); at != std::string::npos;
         at = second.out.find(" cached ", at + 1))
        ++cached_lines;
    CHECK(cached_lines == 2 * 2 + 1);
    CHECK(entries() == warmed);

    CliRun clear = run_cli_with_env(env, "cache clear");
    REQUIRE(clear.status == 0);
    CHECK_THAT(clear.out, Catch::Contains("removed " + std::to_string(warmed) + " programs"));
    CHECK(entries() == 0);

    CliRun bad = run_cli_with_env(env, "cache warm " + quoted((cache.path / "no_such.gltf").string()));
    CHECK(bad.status == 1);
    CHECK(line_count(bad.err) == 1);
    CHECK_THAT(bad.err, Catch::Contains("no_such.gltf"));
    CHECK(entries() == 0);  // nothing compiled before the scene failed
}
