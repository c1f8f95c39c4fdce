// job_file.h: reading and checking a batch job file.
//
// A job file is a JSON object:
//   {
//     "description": "optional text",
//     "defaults": { SETTINGS },
//     "renders": [ { "scene": "Duck/Duck.gltf" | "synthetic": "sphere:64",
//                    "camera": CAMERA, SETTINGS }, ... ]
//   }
// SETTINGS (each optional; a render's own override "defaults"): every render option of
// `clraster render` (settings/render_settings.h), named without its dashes, in the JSON form of
// its command-line value:
//   "width", "height", "samples"  integers ("samples": 1, 4 or 16; no "aov" with more than 1)
//   "ambient"                     a number >= 0
//   "attenuation"                 [KC, KL, KQ], numbers >= 0
//   "shading", "light", "filter", "specular", "coverage", "kernels"
//                                 one of the option's words ("specular" also true | false)
// and
//   "aov"              "depth,normal" or ["depth", "normal"] (see aov.h), or "all"
//   "output"           file name pattern, relative to the job file's directory unless absolute:
//                      {scene} {camera} {frame} {frame:0N} (zero-padded to N digits) {render};
//                      {{ and }} are literal braces (output_pattern.h)
// CAMERA: "auto" (default) | N (the scene's glTF camera N) |
//   {"eye": [x, y, z], "target": [x, y, z], "up": [x, y, z] (default +Y), "fov_degrees": F
//    (default 45), "near": N, "far": F (default |eye - target| / 100 and x 10)} |
//   {"orbit": {"frames": N, "elevation_degrees": E (default: the auto camera's),
//              "distance_scale": S (default 1)}}
//   An orbit is a turntable about the vertical axis through the auto camera's target, starting
//   where the auto camera stands, N frames evenly spaced over 360 degrees.
// Unknown keys are errors (a typo must not be ignored), and so is anything that would make two
// frames write the same file.
#pragma once

#include <string>

#include "batch/job.h"

namespace clr::batch {

// Reads, parses and validates a job file: types, ranges, unknown keys, missing scene files,
// output patterns, extensions and directories, colliding outputs. Creates nothing.
Job load_job(const std::string& path);
// The same for job text already read; base_dir resolves relative scene and output paths.
Job parse_job(const std::string& text, const std::string& path, const std::string& base_dir);

}  // namespace clr::batch
