"""Render passes: the arrays against the CLI's pass files and against the frame's own buffers."""

import numpy as np
import pytest

from conftest import scene_path
from test_render import png_array

W, H = 120, 90


@pytest.fixture(scope="module")
def duck_passes(clraster, renderer):
    scene = clraster.Scene.load(str(scene_path("Duck")))
    frame = renderer.render(scene, width=W, height=H, aov="all")
    return scene, frame, renderer.visibility()


def test_pass_arrays(duck_passes):
    _, frame, _ = duck_passes
    assert set(frame) == {"color", "depth", "window_depth", "normal", "triangle", "material", "coverage"}
    shapes = {"color": (H, W, 4), "normal": (H, W, 3)}
    types = {"color": np.uint8, "depth": np.float32, "window_depth": np.float32, "normal": np.float32,
             "triangle": np.uint32, "material": np.uint32, "coverage": np.uint32}
    for name, array in frame.items():
        assert array.shape == shapes.get(name, (H, W)), name
        assert array.dtype == types[name], name


def test_triangle_and_coverage_equal_the_cli_pass_files(duck_passes, cli, tmp_path):
    _, frame, _ = duck_passes
    cli("render", scene_path("Duck"), "-o", tmp_path / "duck.png", "--width", W, "--height", H, "--aov",
        "triangle,material,coverage")
    # The CLI's 16-bit PNGs: (id + 1) & 0xFFFF for ids, the raw count for coverage.
    triangle = png_array(tmp_path / "duck.triangle.png")[..., 0]
    material = png_array(tmp_path / "duck.material.png")[..., 0]
    coverage = png_array(tmp_path / "duck.coverage.png")[..., 0]
    assert np.array_equal((frame["triangle"] + 1) & 0xFFFF, triangle)
    assert np.array_equal((frame["material"] + 1) & 0xFFFF, material)
    assert np.array_equal(np.minimum(frame["coverage"], 65535), coverage)


def test_passes_agree_with_the_visibility_buffer(clraster, duck_passes):
    scene, frame, keys = duck_passes
    # The visibility buffer is in window rows (bottom first); the passes in image rows.
    keys = keys[::-1]
    ids = (keys & 0xFFFFFFFF).astype(np.uint32)
    window_z = (keys >> 32).astype(np.uint32).view(np.float32)
    assert np.array_equal(frame["triangle"], ids)
    covered = ids != 0xFFFFFFFF
    assert 0.1 * W * H < covered.sum() < W * H
    assert frame["triangle"][covered].max() < scene.triangle_count
    assert np.array_equal(frame["window_depth"][covered], window_z[covered])
    assert np.all(frame["window_depth"][~covered] == 1.0)
    assert np.all(np.isinf(frame["depth"][~covered])) and np.all(np.isfinite(frame["depth"][covered]))
    # Nearer in window z is nearer in eye depth.
    order = np.argsort(frame["window_depth"][covered])
    assert np.all(np.diff(frame["depth"][covered][order]) >= 0)
    lengths = np.linalg.norm(frame["normal"][covered], axis=1)
    assert np.allclose(lengths, 1.0, atol=1e-5)
    assert np.all(frame["normal"][~covered] == 0)
    assert np.all(frame["coverage"][covered] >= 1)
    assert np.all(frame["material"][covered] == 0)  # the Duck has one material
    assert np.all(frame["material"][~covered] == 0xFFFFFFFF)




def test_passes_only_without_colour(clraster, renderer):
    frame = renderer.render(clraster.Scene.load(str(scene_path("Box"))), width=32, height=24, aov=["triangle"],
                            color=None)
    assert set(frame) == {"triangle"}


def test_clip_positions_of_the_frame(clraster, renderer):
    scene = clraster.Scene.load(str(scene_path("Box")))
    renderer.render(scene, width=32, height=24)
    clip = renderer.clip_positions()
    assert clip.dtype == np.float32 and clip.shape[1] == 4 and clip.shape[0] >= 8
    assert np.all(clip[:, 3] > 0)  # the auto camera sees the whole box in front of it
