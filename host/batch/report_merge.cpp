// report_merge.cpp: merging shard reports into one report of the whole job.
#include "batch/report_merge.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "common/error.h"

namespace clr::batch {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

// A frame's record in one report.
struct Sighting {
    size_t report = 0;  // index into the reports
    std::string status;
    const json* entry = nullptr;
};

json read_report(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path.string() + ": cannot read the report");
    std::stringstream text;
    text << in.rdbuf();
    try {
        return json::parse(text.str());
    } catch (const json::parse_error& e) {
        throw Error(path.string() + ": not a JSON report (" + e.what() + ")");
    }
}

const json& field(const json& object, const char* key, json::value_t type, const std::string& where) {
    const auto it = object.find(key);
    const bool number_ok = type == json::value_t::number_unsigned &&
                           (it != object.end() && (it->is_number_unsigned() ||
                                                   (it->is_number_integer() && it->get<long long>() >= 0)));
    if (it == object.end() || (!number_ok && it->type() != type))
        throw Error(where + ": '" + key +
                    "' is missing or has the wrong type (not a clraster batch report?)");
    return *it;
}

// Paths compare as absolute, normalised paths: a report may name them relative to its own run.
std::string normal(const std::string& path) {
    return fs::absolute(path).lexically_normal().string();
}

bool all_exist(const FrameTask& task) {
    std::error_code ec;
    for (const std::string& file : task.files)
        if (!fs::is_regular_file(file, ec)) return false;
    return true;
}

}  // namespace

MergedReport merge_reports(const Job& job, const std::vector<fs::path>& paths) {
    std::vector<json> reports;
    std::vector<std::vector<Sighting>> sightings(job.frames.size());
    for (const fs::path& path : paths) {
        json report = read_report(path);
        const std::string where = path.string();
        if (!report.is_object()) throw Error(where + ": not a JSON object (not a clraster batch report?)");
        const size_t job_frames =
            field(report, "job_frames", json::value_t::number_unsigned, where).get<size_t>();
        if (job_frames != job.frames.size())
            throw Error(where + ": a report of a job of " + std::to_string(job_frames) + " frames, but " +
                        job.path + " has " + std::to_string(job.frames.size()));
        reports.push_back(std::move(report));
    }
    for (size_t r = 0; r < reports.size(); ++r) {
        const std::string where = paths[r].string();
        const json& frames = field(reports[r], "frames", json::value_t::array, where);
        for (size_t k = 0; k < frames.size(); ++k) {
            const json& entry = frames[k];
            const std::string at = where + ": frames[" + std::to_string(k) + "]";
            if (!entry.is_object()) throw Error(at + ": not an object");
            const size_t index = field(entry, "index", json::value_t::number_unsigned, at).get<size_t>();
            if (index >= job.frames.size())
                throw Error(at + ": index " + std::to_string(index) + " is beyond the job's " +
                            std::to_string(job.frames.size()) + " frames");
            const std::string output = field(entry, "output", json::value_t::string, at).get<std::string>();
            if (normal(output) != normal(job.frames[index].output))
                throw Error(at + ": frame " + std::to_string(index) + " wrote '" + output + "', but in " +
                            job.path + " it writes '" + job.frames[index].output +
                            "' (a report of another job?)");
            const std::string status = field(entry, "status", json::value_t::string, at).get<std::string>();
            if (status != "ok" && status != "skipped" && status != "failed")
                throw Error(at + ": unknown status '" + status + "'");
            sightings[index].push_back({r, status, &entry});
        }
    }

    MergedReport merged;
    json frames = json::array();
    double render_ms = 0.0;
    for (size_t i = 0; i < job.frames.size(); ++i) {
        const FrameTask& task = job.frames[i];
        const RenderSpec& spec = job.renders[size_t(task.render)];
        json entry = {{"index", i},
                      {"render", task.render},
                      {"scene", spec.scene_name()},
                      {"camera", spec.camera.label()},
                      {"frame", task.frame},
                      {"output", task.output},
                      {"files", task.files}};
        // The record that rendered the frame (its times) wins over one that found it done; reports
        // come oldest first.
        const Sighting *rendered = nullptr, *skipped = nullptr, *failed = nullptr;
        for (const Sighting& s : sightings[i]) {
            if (s.status == "ok") rendered = &s;  // the last rendering wrote the file there now
            if (s.status == "skipped" && !skipped) skipped = &s;
            if (s.status == "failed") failed = &s;
        }
        const Sighting* done = rendered ? rendered : skipped;
        const bool files_there = all_exist(task);
        std::string status;
        if (done && files_there) {
            status = "ok";
            entry["report"] = paths[done->report].string();
            entry["rendered"] = rendered != nullptr;
            if (rendered) {
                for (const char* key :
                     {"stages", "frame_ms", "readback_ms", "pose_ms", "write_ms", "total_ms"})
                    if (rendered->entry->contains(key)) entry[key] = (*rendered->entry)[key];
                if (rendered->entry->contains("total_ms") && (*rendered->entry)["total_ms"].is_number())
                    render_ms += (*rendered->entry)["total_ms"].get<double>();
            }
            ++merged.ok;
        } else if (failed) {
            status = "failed";
            entry["report"] = paths[failed->report].string();
            const auto error = failed->entry->find("error");
            entry["error"] = error != failed->entry->end() && error->is_string() ? error->get<std::string>()
                                                                                 : std::string("failed");
            merged.failed_frames.push_back(i);
            ++merged.failed;
        } else {
            status = "missing";
            entry["error"] = done ? "reported done, but its files are not all there"
                                  : "in no report (its task was cancelled, failed before writing its report, "
                                    "or never ran)";
            merged.missing_frames.push_back(i);
            ++merged.missing;
        }
        entry["status"] = status;
        frames.push_back(std::move(entry));
    }

    json sources = json::array();
    for (size_t r = 0; r < reports.size(); ++r) {
        json source = {{"file", paths[r].string()}};
        for (const char* key :
             {"shard", "shard_order", "device", "shard_frames", "rendered", "skipped", "failed", "total_ms"})
            if (reports[r].contains(key)) source[key] = reports[r][key];
        sources.push_back(std::move(source));
    }
    merged.report = {{"job", job.path},
                     {"job_frames", job.frames.size()},
                     {"reports", std::move(sources)},
                     {"ok", merged.ok},
                     {"failed", merged.failed},
                     {"missing", merged.missing},
                     {"failed_frames", merged.failed_frames},
                     {"missing_frames", merged.missing_frames},
                     {"render_ms", std::round(render_ms * 1000.0) / 1000.0},
                     {"frames", std::move(frames)}};
    return merged;
}

fs::path job_run_directory(const Job& job) {
    fs::path common;
    bool first = true;
    for (const FrameTask& task : job.frames)
        for (const std::string& file : task.files) {
            const fs::path dir = fs::absolute(file).lexically_normal().parent_path();
            if (first) {
                common = dir;
                first = false;
                continue;
            }
            fs::path shared;
            for (auto a = common.begin(), b = dir.begin(); a != common.end() && b != dir.end() && *a == *b;
                 ++a, ++b)
                shared /= *a;
            common = shared;
        }
    if (first) common = fs::absolute(job.path).lexically_normal().parent_path();
    return common / ("slurm-" + fs::path(job.path).stem().string());
}

std::vector<fs::path> reports_in(const fs::path& folder) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) throw Error(folder.string() + ": no such folder of reports");
    std::vector<fs::path> reports;
    for (const fs::directory_entry& e : fs::directory_iterator(folder, ec))
        if (e.is_regular_file(ec) && e.path().extension() == ".json" &&
            e.path().filename().string()[0] != '.')
            reports.push_back(e.path());
    if (ec) throw Error(folder.string() + ": cannot list the folder: " + ec.message());
    // Oldest first (submission order), by name among reports written at the same time.
    std::vector<std::pair<fs::file_time_type, fs::path>> dated;
    for (const fs::path& report : reports) dated.emplace_back(fs::last_write_time(report, ec), report);
    std::sort(dated.begin(), dated.end());
    for (size_t i = 0; i < dated.size(); ++i) reports[i] = dated[i].second;
    return reports;
}

std::string index_ranges(const std::vector<size_t>& indices) {
    std::string text;
    for (size_t i = 0; i < indices.size();) {
        size_t j = i;
        while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
        if (!text.empty()) text += ", ";
        text += std::to_string(indices[i]);
        if (j > i) text += "-" + std::to_string(indices[j]);
        i = j + 1;
    }
    return text;
}

}  // namespace clr::batch
