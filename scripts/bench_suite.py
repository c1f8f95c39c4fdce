#!/usr/bin/env python3
"""The benchmark suite: clraster against Mesa's llvmpipe, scene by scene (run through scripts/bench).

For each scene and resolution it renders the CONVENTIONS.md reference image twice, with
`clraster render --camera auto --light headlight` on PoCL (POCL_MAX_PTHREAD_COUNT=T) and with
clraster-gl-reference on llvmpipe (LP_NUM_THREADS=T), both timing N frames after a warm-up frame
(with --rounds R, R times each, the two alternating, the ratio the median of the rounds'), then
compares the two images (pixels differing, max abs error and PSNR on 8-bit sRGB, mean FLIP
with llvmpipe as the reference). It prints Markdown tables and writes every number to a JSON file.
Timings are never asserted: this is a measurement, not a test.
"""

import argparse
import datetime
import fnmatch
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys

import flip_evaluator
import numpy as np
from PIL import Image

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The scene list: CONVENTIONS.md's synthetic scenes and real ones from ../shared/scenes/.
# skinned:100000 is clraster's skinning benchmark (README, "Synthetic scenes"): its vertex stage
# skins and morphs every vertex, and its share of the frame is reported.
SYNTHETIC_SCENES = ["sphere:10000", "sphere:1000000", "sphere:4000000", "quads:16", "quads:16:tex",
                    "skinned:100000"]
SHARED_SCENES = ["MetalRoughSpheresNoTextures", "Duck", "WaterBottle", "NormalTangentTest", "DamagedHelmet"]
# Scenes whose own lighting (--light scene: KHR_lights_punctual, emissive, vertex colours,
# metallicRoughness textures, unlit, blending) gives another image than the headlight also run in
# that mode, as "NAME light=scene"; which ones is found by rendering both at a small size.
LIGHT_PROBE_SIZE = (96, 72)
RESOLUTIONS = [(1920, 1080), (3840, 2160)]
# --scaling: cost against triangles (sphere sizes at 1920x1080), against pixels (sphere:1000000 at
# four sizes) and the large case, 10 million triangles at 3840x2160.
SCALING_SPHERES = ["sphere:10000", "sphere:100000", "sphere:1000000", "sphere:4000000"]
SCALING_RESOLUTIONS = [(960, 540), (1920, 1080), (2880, 1620), (3840, 2160)]
LARGE_CASE = ("sphere:10000000", 3840, 2160)


class RunFailed(Exception):
    pass


def parse_args():
    p = argparse.ArgumentParser(
        prog="scripts/bench",
        description="clraster against Mesa's llvmpipe: frame times, throughput, memory, image difference.")
    p.add_argument("--quick", action="store_true",
                   help="1920x1080 only and fewer frames (default 3 instead of 10)")
    p.add_argument("--scenes", default="",
                   help="comma-separated scene names or shell patterns (sphere:*,Duck); a name that is "
                        "not in the default list is run too: a synthetic spec, a scene folder of "
                        "--scene-dir or a .gltf/.glb path")
    p.add_argument("--resolutions", default="",
                   help="comma-separated WxH list (default 1920x1080,3840x2160; --quick: 1920x1080)")
    p.add_argument("--frames", type=int, default=0, help="timed frames after the warm-up frame")
    p.add_argument("--rounds", type=int, default=1,
                   help="runs of each renderer per case, alternating (clraster, llvmpipe, clraster, ...): "
                        "each renderer's figures are its median-time run's, the ratio the median of the "
                        "rounds' ratios (default 1; more for a noisy machine)")
    p.add_argument("--threads", type=int, default=len(os.sched_getaffinity(0)),
                   help="POCL_MAX_PTHREAD_COUNT and LP_NUM_THREADS (default: nproc)")
    p.add_argument("--build", default="build", help="build folder holding clraster and bench/")
    p.add_argument("--scene-dir", default=os.path.normpath(os.path.join(ROOT, "..", "shared", "scenes")),
                   help="folder of the shared glTF scenes (default ../shared/scenes)")
    p.add_argument("--json", default=os.path.join("out", "bench-results.json"),
                   help="results file (default out/bench-results.json)")
    p.add_argument("--images", default=os.path.join("out", "bench"),
                   help="folder for both renderers' images (default out/bench)")
    p.add_argument("--timeout", type=int, default=1800, help="seconds allowed for one render")
    p.add_argument("--no-scene-lights", action="store_true",
                   help="skip the --light scene variants of the scenes whose own lighting differs")
    p.add_argument("--limits", action="store_true",
                   help="also measure the device's memory bandwidth and vector arithmetic rate "
                        "(clraster-device-limits) and print each stage's bytes and operations per "
                        "triangle or pixel as a fraction of them")
    p.add_argument("--scaling", action="store_true",
                   help="instead of the scene list: sphere:10^4..4*10^6 at 1920x1080, sphere:1000000 at "
                        "960x540..3840x2160 and sphere:10000000 at 3840x2160, with a linear fit of time "
                        "and memory against triangles and pixels")
    args = p.parse_args()
    if args.frames <= 0:
        args.frames = 3 if args.quick else 10
    if args.threads < 1:
        p.error("--threads must be at least 1")
    if args.rounds < 1:
        p.error("--rounds must be at least 1")
    return args


def parse_resolutions(text, quick):
    if not text:
        return RESOLUTIONS[:1] if quick else RESOLUTIONS
    sizes = []
    for item in text.split(","):
        m = re.fullmatch(r"(\d+)x(\d+)", item.strip())
        if not m:
            sys.exit(f"bench: --resolutions '{item}': expected WxH")
        sizes.append((int(m.group(1)), int(m.group(2))))
    return sizes


def scene_source(name, scene_dir):
    """(kind, argument) for a scene name: ('synthetic', spec) or ('file', path); None if missing."""
    if re.fullmatch(r"(sphere|quads):\d+(:tex)?|skinned:\d+", name):
        return ("synthetic", name)
    if name.endswith((".gltf", ".glb")):
        return ("file", name) if os.path.isfile(name) else None
    for ext in (".gltf", ".glb"):
        path = os.path.join(scene_dir, name, name + ext)
        if os.path.isfile(path):
            return ("file", os.path.normpath(path))
    return None


def select_scenes(filter_text):
    defaults = SYNTHETIC_SCENES + SHARED_SCENES
    if not filter_text:
        return defaults
    chosen = []
    for term in [t.strip() for t in filter_text.split(",") if t.strip()]:
        matches = [s for s in defaults if fnmatch.fnmatchcase(s, term)]
        if not matches and not any(ch in term for ch in "*?["):
            matches = [term]  # a scene outside the default list
        if not matches:
            sys.exit(f"bench: --scenes '{term}' matches no scene")
        chosen += [m for m in matches if m not in chosen]
    return chosen


def command_output(cmd):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def debian_version(package):
    return command_output(["dpkg-query", "-W", "-f", "${Version}", package]) or "unknown"


def describe_machine(threads):
    cpu = "unknown CPU"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    memory_gib = 0.0
    with open("/proc/meminfo") as f:
        for line in f:
            if line.startswith("MemTotal:"):
                memory_gib = int(line.split()[1]) / 2**20
    os_name = "Linux"
    if os.path.isfile("/etc/os-release"):
        with open("/etc/os-release") as f:
            for line in f:
                if line.startswith("PRETTY_NAME="):
                    os_name = line.split("=", 1)[1].strip().strip('"')
    commit = command_output(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"]) or "unknown"
    if command_output(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"]):
        commit += " + local changes"
    return {
        "cpu": cpu,
        "logical_cpus": os.cpu_count(),
        "memory_gib": round(memory_gib, 1),
        "os": os_name,
        "kernel": os.uname().release,
        "pocl": debian_version("libpocl2"),
        "mesa": debian_version("libgl1-mesa-dri"),
        "threads": threads,
        "clraster_commit": commit,
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
    }


def run_timed(cmd, env_extra, time_file, timeout):
    """Runs a renderer under /usr/bin/time -v; returns (its --stats json object, peak RSS bytes)."""
    env = dict(os.environ)
    env.update(env_extra)
    try:
        p = subprocess.run(["/usr/bin/time", "-v", "-o", time_file] + cmd, env=env, capture_output=True,
                           text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise RunFailed(f"timed out after {timeout} s")
    if p.returncode != 0:
        lines = [line for line in p.stderr.splitlines() if line.strip()]
        raise RunFailed(lines[-1] if lines else f"exit status {p.returncode}")
    stats = None
    for line in p.stdout.splitlines():
        if line.startswith("{"):
            stats = json.loads(line)
    if stats is None:
        raise RunFailed("no --stats json output")
    peak_rss = None
    with open(time_file) as f:
        for line in f:
            if "Maximum resident set size" in line:
                peak_rss = int(line.rsplit(":", 1)[1]) * 1024
    return stats, peak_rss


def load_rgb8(path):
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=np.uint8)


def compare_images(clraster_png, llvmpipe_png):
    """Differences of clraster's image from llvmpipe's, on the 8-bit sRGB values both wrote."""
    test, reference = load_rgb8(clraster_png), load_rgb8(llvmpipe_png)
    if test.shape != reference.shape:
        raise RunFailed(f"image sizes differ: {test.shape} and {reference.shape}")
    diff = np.abs(test.astype(np.int16) - reference.astype(np.int16))
    per_pixel = diff.max(axis=2)
    mse = float(np.mean(diff.astype(np.float64) ** 2))
    _, mean_flip, _ = flip_evaluator.evaluate(reference.astype(np.float32) / 255.0,
                                              test.astype(np.float32) / 255.0, "LDR",
                                              applyMagma=False)
    return {
        "pixels": int(per_pixel.size),
        "pixels_differing": int(np.count_nonzero(per_pixel)),
        # How far the differing pixels are off (largest channel difference of each pixel).
        "pixels_differing_by": {
            "1": int(np.count_nonzero(per_pixel == 1)),
            "2-3": int(np.count_nonzero((per_pixel >= 2) & (per_pixel <= 3))),
            "4-15": int(np.count_nonzero((per_pixel >= 4) & (per_pixel <= 15))),
            "16+": int(np.count_nonzero(per_pixel >= 16)),
        },
        "max_abs_error": int(diff.max()),
        "psnr_db": None if mse == 0 else 10.0 * math.log10(255.0**2 / mse),  # None: identical
        "mean_flip": float(mean_flip),
    }


def throughput(stats):
    seconds = stats["frame_ms_median"] / 1000.0
    if seconds <= 0:
        return None, None
    return stats["triangles"] / seconds, stats["width"] * stats["height"] / seconds


def scene_args_of(source):
    kind, target = source
    return ["--synthetic", target] if kind == "synthetic" else [target]


def scene_lighting_differs(args, source, clraster):
    """True when `--light scene` renders another image than `--light headlight` (a small probe)."""
    if source[0] == "synthetic":
        return False
    w, h = LIGHT_PROBE_SIZE
    images = []
    for light in ("headlight", "scene"):
        png = os.path.join(args.images, f"light-probe-{light}.png")
        p = subprocess.run([clraster, "render"] + scene_args_of(source) +
                           ["--camera", "auto", "--light", light, "--width", str(w), "--height", str(h), "-o", png],
                           capture_output=True, text=True)
        if p.returncode != 0:
            return False
        images.append(load_rgb8(png))
        os.remove(png)
    return not np.array_equal(images[0], images[1])


def run_case(args, name, source, width, height, clraster, gl_reference, light="headlight"):
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", name)
    stem = os.path.join(args.images, f"{slug}-{width}x{height}")
    scene_args = scene_args_of(source)
    common = ["--width", str(width), "--height", str(height), "--frames", str(args.frames), "--stats", "json"]
    time_file = stem + ".time.txt"
    result = {"scene": name, "width": width, "height": height, "light": light}
    clr_png, gl_png = stem + ".clraster.png", stem + ".llvmpipe.png"
    for stale in (clr_png, gl_png):  # a failed render must not be compared with an older image
        if os.path.exists(stale):
            os.remove(stale)
    runs = [
        ("clraster", [clraster, "render"] + scene_args +
         ["--camera", "auto", "--light", light, "-o", clr_png] + common,
         {"POCL_MAX_PTHREAD_COUNT": str(args.threads)}, clr_png),
        # LIBGL_ALWAYS_SOFTWARE: Mesa's software rasteriser even where the machine has a GPU.
        ("llvmpipe", [gl_reference] + scene_args + ["-o", gl_png] + common,
         {"LP_NUM_THREADS": str(args.threads), "LIBGL_ALWAYS_SOFTWARE": "1", "GALLIUM_DRIVER": "llvmpipe"},
         gl_png),
    ]
    # Each round runs both renderers back to back, so a drift of the machine's speed between
    # rounds moves both and leaves the round's ratio.
    measured = {label: [] for label, _, _, _ in runs}
    for _ in range(args.rounds):
        for label, cmd, env, png in runs:
            if label in result:
                continue  # it failed in an earlier round
            try:
                stats, peak_rss = run_timed(cmd, env, time_file, args.timeout)
            except RunFailed as e:
                result[label] = {"error": str(e)}
                continue
            if label == "llvmpipe" and "llvmpipe" not in stats.get("device", ""):
                result[label] = {"error": f"OpenGL driver is '{stats.get('device')}', not llvmpipe"}
                continue
            triangles_per_s, pixels_per_s = throughput(stats)
            stats.update(peak_host_bytes=peak_rss, triangles_per_s=triangles_per_s, pixels_per_s=pixels_per_s,
                         image=png)
            measured[label].append(stats)
    for label, _, _, _ in runs:
        if label not in result:
            # The run of median frame time (the lower middle one for an even count).
            ordered = sorted(measured[label], key=lambda st: st["frame_ms_median"])
            result[label] = ordered[(len(ordered) - 1) // 2]
    if os.path.exists(time_file):
        os.remove(time_file)
    ok = all("error" not in result[label] for label in ("clraster", "llvmpipe"))
    if ok:
        ratios = sorted(c["frame_ms_median"] / g["frame_ms_median"]
                        for c, g in zip(measured["clraster"], measured["llvmpipe"]) if g["frame_ms_median"] > 0)
        result["round_ratios"] = ratios
        result["ratio_clraster_over_llvmpipe"] = statistics.median(ratios) if ratios else None
        if light == "headlight":
            try:
                result["difference"] = compare_images(clr_png, gl_png)
            except RunFailed as e:
                result["difference"] = {"error": str(e)}
        else:
            # clraster-gl-reference draws CONVENTIONS.md's headlight image only: the time is
            # compared with its frame of the same scene and size, the images are not.
            result["difference"] = None
    return result


# ---- tables ----

def rounds_note(rounds):
    if rounds == 1:
        return ""
    return (f", {rounds} rounds of the two renderers alternating per case (each renderer's figures from "
            f"its median-time run, the ratio the median of the rounds' ratios)")


def ms(value):
    return f"{value:.1f}" if value >= 10 else f"{value:.2f}"


def per_second(value):
    """A rate with an SI prefix and three significant digits: 27.4, 87.9k, 3.35M, 1.20G."""
    if value is None:
        return "-"
    for scale, prefix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if value >= scale:
            return f"{value / scale:.3g}{prefix}"
    return f"{value:.3g}"


def mib(value):
    return "-" if value is None else f"{value / 2**20:.0f}"


def error_of(result):
    for label in ("clraster", "llvmpipe"):
        if "error" in result.get(label, {}):
            return f"{label} failed: {result[label]['error']}"
    if "error" in (result.get("difference") or {}):
        return result["difference"]["error"]
    return None


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def scaling_cases():
    cases = [(s, 1920, 1080) for s in SCALING_SPHERES]
    cases += [("sphere:1000000", w, h) for w, h in SCALING_RESOLUTIONS if (w, h) != (1920, 1080)]
    return cases + [LARGE_CASE]


def linear_fit(points):
    """Least squares value = a + b triangles + c pixels over (triangles, pixels, value) points."""
    m = np.array([[1.0, t, p] for t, p, _ in points])
    v = np.array([value for _, _, value in points])
    coefficients, *_ = np.linalg.lstsq(m, v, rcond=None)
    return coefficients, m @ coefficients


def scaling_tables(report):
    """Frame time and device memory against triangles and pixels: a fit of a + b T + c P over the
    sweep (the large case excluded, so it tests the fit) and each run's deviation from it."""
    runs = [r for r in report["results"] if not error_of(r)]
    if len(runs) < 4:
        return ""
    sweep = [r for r in runs if (r["scene"], r["width"], r["height"]) != LARGE_CASE]
    out = []
    for label in ("clraster", "llvmpipe"):
        key = lambda r: (r[label]["triangles"], r[label]["width"] * r[label]["height"])
        points = [key(r) + (r[label]["frame_ms_median"],) for r in sweep]
        (a, b, c), _ = linear_fit(points)
        rows = []
        for r in runs:
            t, p = key(r)
            predicted = a + b * t + c * p
            measured = r[label]["frame_ms_median"]
            rows.append([r["scene"], f"{r['width']}x{r['height']}", f"{t:,}", ms(measured), ms(predicted),
                         f"{100.0 * (measured - predicted) / predicted:+.0f}%",
                         mib(r[label].get("device_bytes")), mib(r[label].get("peak_host_bytes"))])
        out += [f"{label}: frame ms = {a:.2f} + {b * 1e6:.2f} ns x triangles + {c * 1e6:.2f} ns x pixels "
                f"(least squares over the sweep; the last row is outside it)", "",
                table(["scene", "size", "triangles", "median ms", "fit ms", "off fit", "device MiB",
                       "peak host MiB"], rows), ""]
    memory = [(r["clraster"]["triangles"], r["clraster"]["width"] * r["clraster"]["height"],
               r["clraster"]["device_bytes"]) for r in runs if r["clraster"].get("device_bytes")]
    if len(memory) >= 3:
        (a, b, c), _ = linear_fit(memory)
        out.append(f"clraster device memory: {a / 2**20:.1f} MiB + {b:.1f} bytes per triangle + {c:.1f} bytes "
                   f"per pixel (least squares over every run above)")
    return "\n".join(out)


# --limits: what each kernel must move at least, from the buffer table of kernels/clraster_types.h,
# and roughly how many arithmetic operations it does, counted from the kernel source (each a scalar
# float or integer operation of one lane; 64-bit multiplies count one). Per element of `unit`:
# "vertex" (transformed vertices), "triangle" or "pixel" (samples). V/T is vertices per triangle.
#   name: (unit, bytes(v_per_t), operations)
KERNEL_COSTS = {
    "vertex_transform": ("vertex", lambda vt: 24 + 40, 60),         # position, normal -> clip, world, normal
    "project_vertices": ("vertex", lambda vt: 16 + 16, 45),         # clip -> window vertex
    "project_vertex_groups": ("vertex", lambda vt: 16 + 16, 45),
    "setup_triangles": ("triangle", lambda vt: 12 + 16 * vt + 112 + 16, 75),  # indices, window -> TriSetup, box
    # + the planes (clip -> TriAttributes) as for a drawn triangle; a culled one writes only its
    # 16-byte box: no record, no planes
    "setup_triangle_groups": ("triangle", lambda vt: 12 + 16 * vt + 112 + 16 + 16 * vt + 56, 135),
    "setup_attributes": ("triangle", lambda vt: 64 + 16 * vt + 64, 60),        # TriSetup, clip -> planes
    "count_bins": ("triangle", lambda vt: 16, 10),
    "scatter_bins": ("triangle", lambda vt: 16 + 4, 10),
    "rasterize_tiles": ("pixel", lambda vt: 8, 12),                  # each pixel's key written once
    "rasterize_small_triangles": ("triangle", lambda vt: 16, 20),
    "shade_spans_srgb8": ("pixel", lambda vt: 8 + 4, 150),           # key -> colour (Phong, one light)
    "shade_pixels_srgb8": ("pixel", lambda vt: 8 + 4, 150),
}


def measure_limits(args):
    """The device's achievable bandwidth and FMA rate (clraster-device-limits, same threads)."""
    tool = os.path.join(args.build, "bench", "clraster-device-limits")
    if not os.access(tool, os.X_OK):
        sys.exit(f"bench: {tool} is not built")
    env = dict(os.environ, POCL_MAX_PTHREAD_COUNT=str(args.threads))
    p = subprocess.run([tool], capture_output=True, text=True, env=env)
    if p.returncode != 0:
        sys.exit(f"bench: clraster-device-limits failed: {p.stderr.strip()}")
    return json.loads(p.stdout)


def limits_tables(report):
    """Per case and kernel: its time, bytes and operations per element, and the fraction of the
    device's stream bandwidth and FMA rate (counted as 2 operations per FMA) it reaches."""
    limits = report["limits"]
    bandwidth = max(limits["copy_bytes_per_s"], limits["triad_bytes_per_s"])
    ops_rate = limits["fma_flops_per_s"]
    out = [f"Device limits ({limits['device']}, {limits['compute_units']} compute units): stream copy "
           f"{limits['copy_bytes_per_s'] / 1e9:.1f} GB/s, triad {limits['triad_bytes_per_s'] / 1e9:.1f} GB/s, "
           f"FMA chains at {limits['fma_lanes']} lanes {limits['fma_flops_per_s'] / 1e9:.1f} GFLOP/s "
           f"(best of the runs). Per kernel: bytes and operations per element, the rate they were "
           f"moved or done at, and that rate as a fraction of the limit (1.0 = at the machine's limit):",
           ""]
    rows = []
    for r in report["results"]:
        if error_of(r):
            continue
        c = r["clraster"]
        vt = c.get("vertices", 0) / max(c["triangles"], 1)
        counts = {"vertex": c.get("vertices", 0), "triangle": c["triangles"], "pixel": c["width"] * c["height"]}
        for stage, kernels in c.get("stage_kernels", {}).items():
            for kernel, kernel_ms in kernels.items():
                if kernel not in KERNEL_COSTS or kernel_ms <= 0:
                    continue
                unit, bytes_of, ops = KERNEL_COSTS[kernel]
                n = counts[unit]
                if n == 0:
                    continue
                per = bytes_of(vt)
                seconds = kernel_ms / 1000.0
                rows.append([case_name(r), f"{r['width']}x{r['height']}", kernel, ms(kernel_ms),
                             f"{per:.0f} B, {ops} ops / {unit}", f"{1e9 * seconds / n:.2f}",
                             f"{per * n / seconds / bandwidth:.3f}", f"{ops * n / seconds / ops_rate:.4f}"])
    out.append(table(["scene", "size", "kernel", "median ms", "per element", "ns per element",
                      "of bandwidth", "of FMA rate"], rows))
    return "\n".join(out)


def case_name(result):
    return result["scene"] + (" light=scene" if result.get("light") == "scene" else "")


def render_tables(report):
    m = report["machine"]
    gl_device = next((r["llvmpipe"]["device"] for r in report["results"]
                      if "device" in r.get("llvmpipe", {})), "llvmpipe")
    clr_device = next((r["clraster"]["device"] for r in report["results"]
                       if "device" in r.get("clraster", {})), "PoCL")
    out = [
        f"Machine: {m['cpu']}, {m['logical_cpus']} logical CPUs, {m['memory_gib']} GiB, {m['os']}. "
        f"clraster {m['clraster_commit']} on PoCL {m['pocl']} ({clr_device}, "
        f"POCL_MAX_PTHREAD_COUNT={m['threads']}); "
        f"{gl_device}, Mesa {m['mesa']} (LP_NUM_THREADS={m['threads']}). "
        f"{report['frames']} timed frame{'s' if report['frames'] != 1 else ''} after 1 warm-up frame"
        f"{rounds_note(report.get('rounds', 1))}; "
        f"{m['date']}.",
        "",
    ]
    main_rows, speed_rows, stage_rows, failures = [], [], [], []
    stage_names = []
    for r in report["results"]:
        for s in r.get("clraster", {}).get("stages", {}):
            if s not in stage_names:
                stage_names.append(s)
    for r in report["results"]:
        size = f"{r['width']}x{r['height']}"
        problem = error_of(r)
        if problem:
            failures.append(f"- {case_name(r)} {size}: {problem}")
            continue
        c, g, d = r["clraster"], r["llvmpipe"], r["difference"]
        ratio = r["ratio_clraster_over_llvmpipe"]
        if d is None:  # scene lights: llvmpipe's time is its headlight frame's; no image comparison
            image_columns = ["-", "-", "-", "-"]
        else:
            share = 100.0 * d["pixels_differing"] / d["pixels"]
            image_columns = ["inf" if d["psnr_db"] is None else f"{d['psnr_db']:.1f}", d["max_abs_error"],
                             f"{d['pixels_differing']:,} ({share:.3f}%)", f"{d['mean_flip']:.5f}"]
        main_rows.append([
            case_name(r), size, f"{c['triangles']:,}",
            f"{ms(c['frame_ms_median'])} / {ms(c['frame_ms_min'])}",
            f"{ms(g['frame_ms_median'])} / {ms(g['frame_ms_min'])}",
            "-" if ratio is None else f"{ratio:.2f}",
        ] + image_columns)
        speed_rows.append([
            case_name(r), size, f"{per_second(c['triangles_per_s'])} / {per_second(g['triangles_per_s'])}",
            f"{per_second(c['pixels_per_s'])} / {per_second(g['pixels_per_s'])}",
            f"{mib(c['peak_host_bytes'])} / {mib(g['peak_host_bytes'])}",
            f"{mib(c['device_bytes'])} / {mib(g['device_bytes'])}",
        ])
        vertex_share = 100.0 * c["stages"].get("vertex_transform", 0.0) / c["frame_ms_median"]
        stage_rows.append([case_name(r), size] + [ms(c["stages"].get(s, 0.0)) for s in stage_names] + [
            f"{vertex_share:.1f}%",
            f"{ms(c['compile_ms'])}{' (cached)' if c.get('program_from_cache') else ''}",
            ms(c["upload_ms"]), ms(c["readback_ms"]),
            ms(g["stages"]["draw_calls"]), ms(g["stages"]["finish"]), ms(g["warmup_ms"]), ms(g["upload_ms"]),
            ms(g["readback_ms"]),
        ])
    out.append(table(["scene", "size", "triangles", "clraster median / min ms", "llvmpipe median / min ms",
                      "clraster / llvmpipe", "PSNR dB", "max abs", "pixels differing", "mean FLIP"],
                     main_rows))
    out += ["", table(["scene", "size", "triangles/s clraster / llvmpipe", "pixels/s clraster / llvmpipe",
                       "peak host MiB clraster / llvmpipe", "device MiB clraster / llvmpipe"], speed_rows)]
    out += ["", "Per-stage medians and one-off costs, ms (llvmpipe: draw calls = vertex shading, setup and "
                "binning on the calling thread; finish = rasterisation and fragment shading in its threads):",
            "", table(["scene", "size"] + stage_names + ["vertex share", "compile", "upload", "readback",
                                                          "GL draw calls", "GL finish", "GL warm-up",
                                                          "GL upload", "GL readback"], stage_rows)]
    if failures:
        out += ["", "Failed:"] + failures
    if report.get("limits"):
        out += ["", limits_tables(report)]
    if report.get("scaling"):
        out += ["", "Scaling:", "", scaling_tables(report)]
    return "\n".join(out)


def main():
    args = parse_args()
    resolutions = parse_resolutions(args.resolutions, args.quick)
    clraster = os.path.join(args.build, "clraster")
    gl_reference = os.path.join(args.build, "bench", "clraster-gl-reference")
    for binary in (clraster, gl_reference):
        if not os.access(binary, os.X_OK):
            sys.exit(f"bench: {binary} is not built (EGL and GL development files found at configure time?)")
    if not os.access("/usr/bin/time", os.X_OK):
        sys.exit("bench: /usr/bin/time is missing (Debian package 'time')")
    os.makedirs(args.images, exist_ok=True)

    report = {"machine": describe_machine(args.threads), "frames": args.frames, "rounds": args.rounds,
              "results": [],
              "skipped": []}
    if args.scaling:
        report["scaling"] = True
        cases = [(name, scene_source(name, args.scene_dir), w, h) for name, w, h in scaling_cases()]
    else:
        cases = []
        for name in select_scenes(args.scenes):
            source = scene_source(name, args.scene_dir)
            if source is None:
                print(f"bench: skipping {name}: not found in {args.scene_dir}", file=sys.stderr)
                report["skipped"].append(name)
                continue
            lights = ["headlight"]
            if not args.no_scene_lights and scene_lighting_differs(args, source, clraster):
                lights.append("scene")
            cases += [(name, source, width, height, light) for light in lights for width, height in resolutions]
    if args.scaling:
        cases = [case + ("headlight",) for case in cases]
    if args.limits:
        report["limits"] = measure_limits(args)
    for name, source, width, height, light in cases:
        print(f"bench: {name}{' light=scene' if light == 'scene' else ''} {width}x{height} ...", file=sys.stderr,
              flush=True)
        result = run_case(args, name, source, width, height, clraster, gl_reference, light)
        report["results"].append(result)
        problem = error_of(result)
        if problem:
            print(f"bench:   {problem}", file=sys.stderr)
        else:
            print(f"bench:   clraster {result['clraster']['frame_ms_median']:.2f} ms, "
                  f"llvmpipe {result['llvmpipe']['frame_ms_median']:.2f} ms", file=sys.stderr)
        # Written after every case, so an interrupted run keeps what it measured.
        with open(args.json + ".tmp", "w") as f:
            json.dump(report, f, indent=2)
        shutil.move(args.json + ".tmp", args.json)
    print(render_tables(report))
    print(f"\nbench: results in {args.json}, images in {args.images}/", file=sys.stderr)
    return 1 if any(error_of(r) for r in report["results"]) else 0


if __name__ == "__main__":
    sys.exit(main())
