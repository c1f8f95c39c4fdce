"""The module's images against `clraster render`'s files, bit for bit, and what the arrays are."""

import json
import threading
import time

import numpy as np
import pytest

from conftest import SOURCE_DIR, scene_path
from image_files import read_png


def cli_image(cli, tmp_path, scene_args, *options, name="cli.png"):
    out = tmp_path / name
    cli("render", *scene_args, "-o", out, *options)
    return out


def png_array(path):
    width, height, channels, depth, data = read_png(path)
    dtype = np.uint8 if depth == 8 else np.dtype(">u2")
    return np.frombuffer(data, dtype=dtype).reshape(height, width, channels).astype(
        np.uint8 if depth == 8 else np.uint16)


CASES = [
    ("Duck", {}, []),
    ("Duck", {"light": "headlight"}, ["--light", "headlight"]),
    ("Box", {"shading": "flat", "specular": False}, ["--shading", "flat", "--specular", "off"]),
    ("BoxVertexColors", {"samples": 4}, ["--samples", "4"]),
    ("TextureCoordinateTest", {"filter": "nearest", "kernels": "general"},
     ["--filter", "nearest", "--kernels", "general"]),
]


@pytest.mark.parametrize("name,kwargs,flags", CASES, ids=[f"{c[0]}-{'-'.join(c[2]) or 'default'}" for c in CASES])
def test_image_equals_cli_png(clraster, renderer, cli, tmp_path, name, kwargs, flags):
    path = scene_path(name)
    image = renderer.render(clraster.Scene.load(str(path)), width=160, height=120, **kwargs)
    want = png_array(cli_image(cli, tmp_path, [path], "--width", 160, "--height", 120, *flags))
    assert image.dtype == np.uint8 and image.shape == (120, 160, 4)
    # The CLI writes RGB (alpha is 255 everywhere: the frame is opaque).
    assert want.shape == (120, 160, 3)
    assert np.all(image[..., 3] == 255)
    differing = int(np.count_nonzero(np.any(image[..., :3] != want, axis=2)))
    assert differing == 0, f"{differing} pixels differ from clraster render's"
    # Not an empty picture: the scene covers a good part of the frame in several shades (a
    # flat-shaded box shows three faces).
    background = image[0, 0]
    assert np.count_nonzero(np.any(image != background, axis=2)) > image.shape[0] * image.shape[1] // 10
    assert len(np.unique(image.reshape(-1, 4), axis=0)) >= 4


@pytest.mark.parametrize("spec,size", [("sphere:2000", (96, 64)), ("quads:3:tex", (80, 120))])
def test_synthetic_equals_cli(clraster, renderer, cli, tmp_path, spec, size):
    scene = clraster.Scene.synthetic(spec)
    image = renderer.render(scene, width=size[0], height=size[1])
    want = png_array(cli_image(cli, tmp_path, ["--synthetic", spec], "--width", size[0], "--height", size[1]))
    assert np.array_equal(image[..., :3], want)
    # Rendering at another size rebuilds what depends on the viewport (quads fill it).
    again = renderer.render(scene, width=size[1], height=size[0])
    want_again = png_array(cli_image(cli, tmp_path, ["--synthetic", spec], "--width", size[1], "--height",
                                     size[0], name="again.png"))
    assert np.array_equal(again[..., :3], want_again)


def test_look_at_camera_equals_batch_job(clraster, renderer, cli, tmp_path):
    path = scene_path("Duck")
    eye, target = [2.0, 1.5, 3.0], [0.0, 0.8, 0.0]
    job = {"renders": [{"scene": str(path), "width": 128, "height": 96, "output": str(tmp_path / "job.png"),
                        "camera": {"eye": eye, "target": target, "fov_degrees": 35}}]}
    (tmp_path / "job.json").write_text(json.dumps(job))
    cli("batch", tmp_path / "job.json", "--quiet")
    camera = clraster.Camera.look_at(eye, target, yfov=35)
    image = renderer.render(clraster.Scene.load(str(path)), camera=camera, width=128, height=96)
    assert np.array_equal(image[..., :3], png_array(tmp_path / "job.png"))
    auto = renderer.render(clraster.Scene.load(str(path)), width=128, height=96)
    assert not np.array_equal(image, auto)  # the camera was used
    assert np.count_nonzero(np.any(image != image[0, 0], axis=2)) > 128 * 96 // 10  # and sees the duck


def test_from_memory_equals_from_file(clraster, renderer):
    path = scene_path("Box")
    from_file = renderer.render(clraster.Scene.load(str(path)), width=64, height=48)
    scene = clraster.Scene.load_bytes(path.read_bytes(), "Box.gltf", str(path.parent))
    assert np.array_equal(renderer.render(scene, width=64, height=48), from_file)


def test_linear_colour_encodes_to_the_srgb8_image(clraster, renderer):
    scene = clraster.Scene.load(str(scene_path("Duck")))
    srgb = renderer.render(scene, width=96, height=72)
    linear = renderer.render(scene, width=96, height=72, color="linear")
    assert linear.dtype == np.float32 and linear.shape == (72, 96, 4)
    c = np.clip(linear[..., :3].astype(np.float64), 0.0, 1.0)
    encoded = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)
    codes = np.floor(encoded * 255.0 + 0.5)
    # Exactly rounded on the device; a double evaluation here may differ only at a rounding tie.
    diff = np.abs(codes - srgb[..., :3])
    assert diff.max() <= 1
    assert np.count_nonzero(diff) <= diff.size // 1000


def test_arrays_own_the_readback_buffers(clraster, renderer):
    image = renderer.render(clraster.Scene.load(str(scene_path("Box"))), width=32, height=32)
    # Not a copy made by NumPy: the array wraps the renderer's buffer and keeps it alive.
    assert image.base is not None and not image.flags.owndata
    assert image.flags.c_contiguous and image.flags.writeable


def test_time_is_the_rest_pose_for_a_static_scene(clraster, renderer):
    scene = clraster.Scene.load(str(scene_path("Duck")))
    assert scene.animations == []
    rest = renderer.render(scene, width=64, height=48)
    assert np.array_equal(renderer.render(scene, width=64, height=48, time=1.5), rest)


def test_time_poses_an_animated_scene_as_the_cli_does(clraster, renderer, cli, tmp_path):
    path = SOURCE_DIR.parent / "shared" / "scenes" / "BoxAnimated" / "BoxAnimated.gltf"
    if not path.exists():
        pytest.skip("no ../shared/scenes (BoxAnimated)")
    scene = clraster.Scene.load(str(path))
    rest = renderer.render(scene, width=96, height=72)
    for seconds in (1.0, 2.5, 1.0):  # back to an earlier time: the pose is replaced, not added
        image = renderer.render(scene, width=96, height=72, time=seconds)
        want = png_array(cli_image(cli, tmp_path, [path], "--width", 96, "--height", 72, "--time", seconds,
                                   name=f"t{seconds}.png"))
        assert np.array_equal(image[..., :3], want), f"time {seconds}"
        assert not np.array_equal(image, rest), f"time {seconds} shows the rest pose"
    assert np.array_equal(renderer.render(scene, width=96, height=72), rest)


def test_gil_released_while_rendering(clraster, renderer):
    # One long render on another thread; this thread notes the longest pause between two of its
    # own iterations meanwhile. Were the GIL held, that pause would be the whole render.
    scene = clraster.Scene.synthetic("sphere:200000")
    other = clraster.Renderer(renderer.device)
    started, finished = threading.Event(), threading.Event()
    took = []

    def render_once():
        started.set()
        t = time.perf_counter()
        other.render(scene, width=1024, height=1024, samples=4)  # upload and frame, ~a second
        took.append(time.perf_counter() - t)
        finished.set()

    thread = threading.Thread(target=render_once)
    thread.start()
    started.wait()
    longest, last = 0.0, time.perf_counter()
    while not finished.is_set():
        now = time.perf_counter()
        longest, last = max(longest, now - last), now
    thread.join()
    assert took[0] > 0.1, "the render was too short to tell"
    assert longest < took[0] / 2, f"this thread stalled {longest:.3f} s of a {took[0]:.3f} s render"


def test_stats_and_reuse(clraster, renderer):
    scene = clraster.Scene.load(str(scene_path("Box")))
    first = renderer.render(scene, width=40, height=30, stats=True, shading="gouraud")
    second = renderer.render(scene, width=40, height=30, stats=True, shading="gouraud")
    assert first["stats"]["triangles"] == 12 == scene.triangle_count
    assert second["stats"]["upload_ms"] == 0.0  # same scene and options: nothing uploaded again
    assert np.array_equal(first["color"], second["color"])


def test_devices_are_the_clis(clraster, cli):
    listed = cli("devices").stdout
    devices = clraster.devices()
    if not devices:
        pytest.skip("no OpenCL device")
    for d in devices:
        assert d.name in listed
        assert d.type in ("cpu", "gpu", "accelerator", "other")
    assert [d.index for d in devices] == list(range(len(devices)))


def test_stubs_installed(clraster):
    import pathlib

    stub = pathlib.Path(clraster._clraster.__file__).with_name("_clraster.pyi")
    text = stub.read_text()
    assert "class Scene" in text and "def devices" in text and "class NativeRenderer" in text
    assert (pathlib.Path(clraster.__file__).with_name("py.typed")).exists()
