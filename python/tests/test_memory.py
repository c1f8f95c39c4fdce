"""A thousand renders in a loop: the process's resident memory must not grow with them."""

import numpy as np

from conftest import scene_path


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def test_thousand_renders_do_not_grow_memory(clraster, renderer):
    scene = clraster.Scene.load(str(scene_path("Duck")))
    for _ in range(50):  # warm-up: program, buffers, allocator pools
        renderer.render(scene, width=64, height=48, aov="triangle")
    before = rss_bytes()
    checksum = 0
    for _ in range(1000):
        frame = renderer.render(scene, width=64, height=48, aov="triangle")
        checksum += int(frame["color"][24, 32, 0])
    grown = rss_bytes() - before
    # Each frame returns ~25 KB of arrays: 1000 leaked frames would be 25 MB.
    assert grown < 4 * 1024 * 1024, f"resident memory grew by {grown / 1e6:.1f} MB over 1000 renders"
    assert checksum == 1000 * int(frame["color"][24, 32, 0])
    print(f"RSS growth over 1000 renders: {grown / 1024:.0f} KiB")
