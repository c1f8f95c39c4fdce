#!/usr/bin/env python3
"""Speed against error: what each shading mode, texture filter and sample count costs and buys
(run through scripts/speed-vs-error).

For every benchmark scene and configuration (shading flat / gouraud / phong; filter nearest /
bilinear / trilinear where the scene has textures; 1, 4 or 16 samples per pixel) it measures
  - time: the median frame time of `clraster render --frames N --stats json` at 1920x1080, and
  - error: the same configuration rendered at a smaller size (480x270 by default) against the
    ground truth, the double-precision oracle at 64 samples per pixel (`clraster reference-render
    --samples 64`, Phong, trilinear) at that size: PSNR and max abs error on the 8-bit sRGB images
    and mean FLIP (flip-evaluator, LDR).
The oracle at 64 samples on 1920x1080 would take far too long, hence the two sizes. It prints a
Markdown table, writes every number to JSON and the table to a Markdown file, and plots PSNR
against frame time per scene with the Pareto front (no configuration both faster and closer to
the ground truth) marked. Timings are measurements, never asserted.
"""

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_suite  # noqa: E402  (the benchmark suite's scene lookup, machine description, timing, image comparison)
from bench_suite import RunFailed  # noqa: E402

ROOT = bench_suite.ROOT
SCENES = ["sphere:10000", "sphere:1000000", "quads:16", "quads:16:tex"] + bench_suite.SHARED_SCENES
QUICK_SCENES = ["sphere:10000", "Duck"]
SHADINGS = ["flat", "gouraud", "phong"]
FILTERS = ["nearest", "bilinear", "trilinear"]
SAMPLES = [1, 4, 16]
GROUND_TRUTH_SAMPLES = 64


def parse_size(text, what):
    m = re.fullmatch(r"(\d+)x(\d+)", text)
    if not m:
        sys.exit(f"speed-vs-error: {what} '{text}': expected WxH")
    return int(m.group(1)), int(m.group(2))


def parse_args():
    p = argparse.ArgumentParser(
        prog="scripts/speed-vs-error",
        description="Frame time against error from a 64-sample oracle, per shading mode, texture filter "
                    "and sample count.")
    p.add_argument("--quick", action="store_true",
                   help=f"scenes {', '.join(QUICK_SCENES)} only and 1 timed frame (to try the script)")
    p.add_argument("--scenes", default="", help="comma-separated scene names instead of the default list")
    p.add_argument("--frames", type=int, default=0, help="timed frames after the warm-up frame (default 3)")
    p.add_argument("--time-size", default="1920x1080", help="size the frame times are measured at")
    p.add_argument("--error-size", default="480x270",
                   help="size the error is measured at, by clraster and the oracle alike")
    p.add_argument("--threads", type=int, default=len(os.sched_getaffinity(0)),
                   help="POCL_MAX_PTHREAD_COUNT (default: nproc)")
    p.add_argument("--build", default="build", help="build folder holding clraster")
    p.add_argument("--scene-dir", default=os.path.normpath(os.path.join(ROOT, "..", "shared", "scenes")),
                   help="folder of the shared glTF scenes (default ../shared/scenes)")
    p.add_argument("--json", default=os.path.join("out", "speed-vs-error.json"), help="results file")
    p.add_argument("--markdown", default="",
                   help="the tables as Markdown (default docs/speed-vs-error.md; --quick: out/)")
    p.add_argument("--plot", default="",
                   help="the plot, PNG (default docs/images/speed-vs-error.png; --quick: out/)")
    p.add_argument("--images", default=os.path.join("out", "speed-vs-error"),
                   help="folder for the error-size images and the ground truths")
    p.add_argument("--timeout", type=int, default=600, help="seconds allowed for one render")
    p.add_argument("--from-json", default="", metavar="FILE",
                   help="render nothing: print the tables and draw the plot from an earlier run's --json file")
    args = p.parse_args()
    if args.frames <= 0:
        args.frames = 1 if args.quick else 3
    args.markdown = args.markdown or os.path.join("out" if args.quick else "docs", "speed-vs-error.md")
    args.plot = args.plot or os.path.join("out" if args.quick else os.path.join("docs", "images"),
                                          "speed-vs-error.png")
    args.time_size = parse_size(args.time_size, "--time-size")
    args.error_size = parse_size(args.error_size, "--error-size")
    return args


def run(cmd, env, timeout):
    try:
        p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise RunFailed(f"timed out after {timeout} s")
    if p.returncode != 0:
        lines = [line for line in p.stderr.splitlines() if line.strip()]
        raise RunFailed(lines[-1] if lines else f"exit status {p.returncode}")
    return p.stdout


def scene_has_textures(clraster, scene_args, env):
    """Whether any material samples a base colour texture (what --light headlight draws)."""
    info = run([clraster, "info"] + scene_args, env, 120)
    return any(line.lstrip().split(" ", 1)[0].isdigit() and line.rstrip().endswith("textured")
               for line in info.splitlines())


def configurations(textured):
    for shading in SHADINGS:
        for texture_filter in (FILTERS if textured else [None]):
            for samples in SAMPLES:
                yield {"shading": shading, "filter": texture_filter, "samples": samples}


def config_args(config):
    args = ["--shading", config["shading"], "--samples", str(config["samples"])]
    if config["filter"]:
        args += ["--filter", config["filter"]]
    return args


def config_label(config):
    parts = [config["shading"]] + ([config["filter"]] if config["filter"] else []) + [f"{config['samples']}spp"]
    return " ".join(parts)


def pareto(points):
    """Indices of the points (time, quality) no other point beats: as fast or faster and at least as
    good, one of them strictly."""
    front = []
    for i, (t, q) in enumerate(points):
        if not any((t2 <= t and q2 >= q) and (t2 < t or q2 > q) for j, (t2, q2) in enumerate(points) if j != i):
            front.append(i)
    return front


def quality_psnr(difference):
    return math.inf if difference["psnr_db"] is None else difference["psnr_db"]


def run_scene(args, name, source, clraster, env, report):
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", name)
    kind, target = source
    scene_args = ["--synthetic", target] if kind == "synthetic" else [target]
    view_args = ["--camera", "auto", "--light", "headlight"]
    (tw, th), (ew, eh) = args.time_size, args.error_size
    truth = os.path.join(args.images, f"{slug}.truth-{GROUND_TRUTH_SAMPLES}spp.png")
    print(f"speed-vs-error: {name}: ground truth (oracle, {GROUND_TRUTH_SAMPLES} samples, {ew}x{eh}) ...",
          file=sys.stderr, flush=True)
    run([clraster, "reference-render"] + scene_args + view_args +
        ["--width", str(ew), "--height", str(eh), "--samples", str(GROUND_TRUTH_SAMPLES), "-o", truth],
        env, args.timeout)
    textured = scene_has_textures(clraster, scene_args, env)
    entry = {"scene": name, "textured": textured, "ground_truth": truth, "results": []}
    report["scenes"].append(entry)
    configs = list(configurations(textured))
    images = [os.path.join(args.images, f"{slug}.{config_label(c).replace(' ', '-')}.png") for c in configs]
    for image in images:
        if os.path.exists(image):
            os.remove(image)  # a failed render must not be compared with an older image
    # The error-size images: one batch job (one process, one device set-up) for all configurations.
    scene_key = {"synthetic": target} if kind == "synthetic" else {"scene": os.path.abspath(target)}
    renders = []
    for config, image in zip(configs, images):
        render = dict(scene_key, camera="auto", shading=config["shading"], samples=config["samples"],
                      output=os.path.abspath(image))
        if config["filter"]:
            render["filter"] = config["filter"]
        renders.append(render)
    job = {"defaults": {"width": ew, "height": eh, "light": "headlight"}, "renders": renders}
    batch_problem = None
    with tempfile.TemporaryDirectory() as scratch:
        job_path = os.path.join(scratch, "job.json")
        with open(job_path, "w") as f:
            json.dump(job, f)
        try:
            run([clraster, "batch", job_path, "--quiet"], env, args.timeout)
        except RunFailed as e:
            batch_problem = str(e)  # frames whose image is missing failed; the others are fine
        for config, image in zip(configs, images):
            label = config_label(config)
            result = dict(config)
            try:
                if not os.path.exists(image):
                    raise RunFailed(f"no image from the batch job ({batch_problem})")
                result["error"] = bench_suite.compare_images(image, truth)
                result["image"] = image
                stats, peak_rss = bench_suite.run_timed(
                    [clraster, "render"] + scene_args + view_args + config_args(config) +
                    ["--width", str(tw), "--height", str(th), "--frames", str(args.frames), "--stats", "json",
                     "-o", os.path.join(scratch, "frame.bmp")],
                    {"POCL_MAX_PTHREAD_COUNT": str(args.threads)}, os.path.join(scratch, "time.txt"),
                    args.timeout)
                stats["peak_host_bytes"] = peak_rss
                result["timing"] = stats
                print(f"speed-vs-error:   {label:28s} {stats['frame_ms_median']:9.1f} ms  "
                      f"PSNR {quality_psnr(result['error']):6.2f} dB  FLIP {result['error']['mean_flip']:.5f}",
                      file=sys.stderr, flush=True)
            except RunFailed as e:
                result["failed"] = str(e)
                print(f"speed-vs-error:   {label}: failed: {e}", file=sys.stderr, flush=True)
            entry["results"].append(result)
    mark_pareto(entry)


def mark_pareto(entry):
    ok = [r for r in entry["results"] if "failed" not in r]
    for metric, quality in (("pareto_psnr", quality_psnr), ("pareto_flip", lambda d: -d["mean_flip"])):
        front = pareto([(r["timing"]["frame_ms_median"], quality(r["error"])) for r in ok])
        for i, r in enumerate(ok):
            r[metric] = i in front


def markdown_tables(report):
    m = report["machine"]
    (tw, th), (ew, eh) = report["time_size"], report["error_size"]
    out = [
        f"Frame time: median of {report['frames']} frame{'s' if report['frames'] != 1 else ''} after a warm-up "
        f"frame at {tw}x{th}. Error: the same configuration at {ew}x{eh} against the double-precision oracle "
        f"at {GROUND_TRUTH_SAMPLES} samples per pixel (Phong, trilinear) at {ew}x{eh}, on 8-bit sRGB; "
        f"mean FLIP is LDR. `--camera auto --light headlight`. {m['cpu']}, {m['logical_cpus']} logical CPUs, "
        f"{m['os']}, PoCL {m['pocl']} (POCL_MAX_PTHREAD_COUNT={m['threads']}), clraster {m['clraster_commit']}, "
        f"{m['date']}. P: on the Pareto front of frame time against PSNR (no configuration both faster and "
        f"closer).",
        "",
    ]
    # The summary: the default shading and filter (Phong, trilinear) at each sample count.
    summary = []
    for entry in report["scenes"]:
        cells = [entry["scene"]]
        for samples in SAMPLES:
            r = next((r for r in entry["results"] if r["shading"] == "phong" and r["samples"] == samples and
                      r["filter"] in (None, "trilinear") and "failed" not in r), None)
            cells += ["-", "-", "-"] if r is None else [
                bench_suite.ms(r["timing"]["frame_ms_median"]),
                "inf" if r["error"]["psnr_db"] is None else f"{r['error']['psnr_db']:.1f}",
                f"{r['error']['mean_flip']:.4f}"]
        fronts = [config_label(r) for r in entry["results"] if r.get("pareto_psnr")]
        summary.append(cells + [str(len(fronts))])
    header = ["scene"]
    for samples in SAMPLES:
        header += [f"{samples} spp ms", f"{samples} spp PSNR", f"{samples} spp FLIP"]
    out += ["Phong (trilinear where textured) at each sample count:", "",
            bench_suite.table(header + ["configurations on the Pareto front"], summary), "",
            "Every configuration:", ""]
    rows, failures = [], []
    for entry in report["scenes"]:
        for r in entry["results"]:
            label = config_label(r)
            if "failed" in r:
                failures.append(f"- {entry['scene']} {label}: {r['failed']}")
                continue
            e, t = r["error"], r["timing"]
            rows.append([entry["scene"], r["shading"], r["filter"] or "-", r["samples"],
                         bench_suite.ms(t["frame_ms_median"]),
                         "inf" if e["psnr_db"] is None else f"{e['psnr_db']:.2f}", e["max_abs_error"],
                         f"{e['mean_flip']:.5f}", "P" if r.get("pareto_psnr") else ""])
    out.append(bench_suite.table(["scene", "shading", "filter", "samples", f"ms at {tw}x{th}", "PSNR dB",
                                  "max abs", "mean FLIP", "Pareto"], rows))
    if failures:
        out += ["", "Failed:"] + failures
    return "\n".join(out)


def plot(report, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    scenes = [s for s in report["scenes"] if any("failed" not in r for r in s["results"])]
    if not scenes:
        return
    columns = min(4, len(scenes))
    rows = (len(scenes) + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.6 * rows), squeeze=False)
    colors = {1: "tab:blue", 4: "tab:orange", 16: "tab:green"}
    markers = {"flat": "s", "gouraud": "D", "phong": "o"}
    fills = {None: "full", "nearest": "none", "bilinear": "left", "trilinear": "full"}
    # Identical 8-bit images have infinite PSNR: drawn at 110 dB, above any finite PSNR of the error
    # size's images (one code value off in one channel of 480x270 is 104 dB).
    identical = 110.0

    def y_of(r):
        return min(quality_psnr(r["error"]), identical)

    for ax, entry in zip(axes.flat, scenes):
        ok = [r for r in entry["results"] if "failed" not in r]
        for r in ok:
            ax.plot(r["timing"]["frame_ms_median"], y_of(r), linestyle="none",
                    marker=markers[r["shading"]], fillstyle=fills[r["filter"]], color=colors[r["samples"]],
                    markersize=6, alpha=0.9)
            if math.isinf(quality_psnr(r["error"])):
                ax.annotate("identical", (r["timing"]["frame_ms_median"], identical), textcoords="offset points",
                            xytext=(6, -10), fontsize=7)
        front = sorted((r["timing"]["frame_ms_median"], y_of(r)) for r in ok if r["pareto_psnr"])
        if front:
            ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="black", linewidth=1,
                    linestyle="--", zorder=0)
            ax.plot([p[0] for p in front], [p[1] for p in front], linestyle="none", marker="o", markersize=12,
                    markerfacecolor="none", markeredgecolor="black", markeredgewidth=0.8)
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(entry["scene"], fontsize=10)
        ax.set_xlabel(f"median frame ms at {report['time_size'][0]}x{report['time_size'][1]}", fontsize=8)
        ax.set_ylabel(f"PSNR dB against the oracle at {GROUND_TRUTH_SAMPLES} spp", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, which="both", linewidth=0.3, alpha=0.5)
    for ax in list(axes.flat)[len(scenes):]:
        ax.axis("off")
    handles = [Line2D([], [], linestyle="none", marker="o", color=c, label=f"{s} spp") for s, c in colors.items()]
    handles += [Line2D([], [], linestyle="none", marker=m, color="gray", label=s) for s, m in markers.items()]
    handles += [Line2D([], [], linestyle="none", marker="o", color="gray", fillstyle=fills[f], label=f)
                for f in FILTERS]
    handles += [Line2D([], [], linestyle="--", color="black", marker="o", markerfacecolor="none", markersize=9,
                       label="Pareto front")]
    fig.legend(handles=handles, loc="lower center", ncol=(len(handles) + 1) // 2, fontsize=8, frameon=False)
    m = report["machine"]
    fig.suptitle(f"clraster: error against frame time, one point per configuration (error at "
                 f"{report['error_size'][0]}x{report['error_size'][1]}, time at {report['time_size'][0]}x"
                 f"{report['time_size'][1]})\n{m['cpu']}, {m['logical_cpus']} CPUs, PoCL {m['pocl']}, "
                 f"{m['threads']} threads; {m['date'][:10]}", fontsize=9)
    fig.tight_layout(rect=(0, 0.07 if rows > 1 else 0.12, 1, 0.93))
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path + ".tmp.png", dpi=110)
    shutil.move(path + ".tmp.png", path)


def write_text(path, text):
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path + ".tmp", "w") as f:
        f.write(text)
    shutil.move(path + ".tmp", path)


def main():
    args = parse_args()
    if args.from_json:
        with open(args.from_json) as f:
            report = json.load(f)
        for entry in report["scenes"]:
            mark_pareto(entry)
        text = markdown_tables(report)
        print(text)
        write_text(args.markdown, text + "\n")
        plot(report, args.plot)
        return 0
    clraster = os.path.join(args.build, "clraster")
    if not os.access(clraster, os.X_OK):
        sys.exit(f"speed-vs-error: {clraster} is not built")
    if not os.access("/usr/bin/time", os.X_OK):
        sys.exit("speed-vs-error: /usr/bin/time is missing (Debian package 'time')")
    os.makedirs(args.images, exist_ok=True)
    env = dict(os.environ, POCL_MAX_PTHREAD_COUNT=str(args.threads))
    names = [s.strip() for s in args.scenes.split(",") if s.strip()] or (QUICK_SCENES if args.quick else SCENES)
    report = {"machine": bench_suite.describe_machine(args.threads), "frames": args.frames,
              "time_size": list(args.time_size), "error_size": list(args.error_size),
              "ground_truth_samples": GROUND_TRUTH_SAMPLES, "scenes": [], "skipped": []}
    for name in names:
        source = bench_suite.scene_source(name, args.scene_dir)
        if source is None:
            print(f"speed-vs-error: skipping {name}: not found in {args.scene_dir}", file=sys.stderr)
            report["skipped"].append(name)
            continue
        try:
            run_scene(args, name, source, clraster, env, report)
        except RunFailed as e:
            print(f"speed-vs-error: {name}: {e}", file=sys.stderr)
            report["scenes"].append({"scene": name, "failed": str(e), "results": []})
        # Written after every scene, so an interrupted run keeps what it measured.
        write_text(args.json, json.dumps(report, indent=2))
    text = markdown_tables(report)
    print(text)
    write_text(args.markdown, text + "\n")
    plot(report, args.plot)
    print(f"\nspeed-vs-error: results in {args.json}, table in {args.markdown}, plot in {args.plot}",
          file=sys.stderr)
    return 1 if any("failed" in s or any("failed" in r for r in s["results"]) for s in report["scenes"]) else 0


if __name__ == "__main__":
    sys.exit(main())
