"""3-D, terrain and an STL structure: a submerged block on flat ground under still water.
Gauges over the ground and over the block's roof read the still level; the block's load is the
weight of the water over its roof (no water under it, the sides cancel)."""

from pathlib import Path

import numpy as np
import pytest

from engine.scene import Scene

from ..terrain.conftest import box_triangles, plane_triangles, write_binary_stl
from .probe_scenes import RHO_G, effect, run_until, simulate

SWL, ROOF, SIDE = 0.1, 0.06, 0.04  # still level, block top, block side (m)


@pytest.fixture(scope="module")
def sim(tmp_path_factory):  # noqa: ANN001, ANN201
    tmp = Path(tmp_path_factory.mktemp("terrain"))
    ground = write_binary_stl(tmp / "ground.stl", plane_triangles(-0.05, -0.05, 0.15, 0.15))
    # The voxeliser keeps every cell the surface crosses (engine.terrain.solid): faces just
    # inside the lattice planes give the 4 x 4 x 6 cells of [0.03, 0.07]^2 x [0, 0.06].
    inset = 2e-4
    block = write_binary_stl(tmp / "block.stl", box_triangles(
        [0.03 + inset, 0.03 + inset, -0.01], [0.07 - inset, 0.07 - inset, ROOF - inset]))
    scene = Scene.model_validate({
        "version": 1, "name": "block", "dimensions": 3,
        "domain": {"min": [0, 0, -0.03], "max": [0.1, 0.1, 0.15]},
        "terrain": {"stl": str(ground)}, "still_water_level": SWL,
        "structures": [{"name": "block", "stl": str(block)}],
        "dx": 0.01, "duration": 1.0, "time_step": {"cfl": 0.25, "max": 0.002}, "alpha": 0.0,
        "outputs": {"frames": [], "images": False},
        "effects": {
            "gauges": {"points": [{"name": "ground", "at": [0.005, 0.005]},
                                  {"name": "roof", "at": [0.05, 0.05]}], "interval": 0.02},
            "loads": {"targets": ["block", "-x", "-z"], "interval": 0.02}},
    })
    s = simulate(scene)
    run_until(s, 0.1)
    return s


def test_gauges_over_terrain_and_a_roof_read_the_still_level(sim) -> None:  # noqa: ANN001
    res = effect(sim, "gauges").results(sim)
    np.testing.assert_allclose(res["eta"][0], SWL, rtol=1e-12)
    # Depth and bed are means over the support, which reaches past the 4 dx roof onto the
    # ground (measured: depth 1.04e-3 above SWL - ROOF there).
    assert res["depth"][0, 0] == pytest.approx(SWL, rel=1e-12)
    assert res["depth"][0, 1] == pytest.approx(SWL - ROOF, rel=2e-3)
    # Over 0.1 s, measured: 1.6e-3 (0.016 dx) in the corner, where the support is cut twice,
    # 7e-4 over the roof; the 3-D tank's water is less still than the 2-D one's.
    assert np.max(np.abs(res["eta"] / SWL - 1)) < 5e-3
    assert res["velocity"].shape == (len(res["time"]), 2, 2)


def test_loads_on_a_structure_are_the_water_over_its_roof(sim) -> None:  # noqa: ANN001
    res = effect(sim, "loads").results(sim)
    weight = RHO_G * (SWL - ROOF) * SIDE**2
    np.testing.assert_allclose(res["force"][:, 0, 2], -weight, rtol=0.02)
    assert np.all(np.abs(res["force"][:, 0, :2]) < 0.01 * weight)
    # The floor under the water is the terrain, so the domain floor carries nothing; the
    # -x side carries rho g H^2 w / 2 over the water's height above the ground.
    assert not np.any(res["force"][:, 2])
    np.testing.assert_allclose(res["force"][:, 1, 0], -RHO_G * SWL**2 / 2 * 0.1, rtol=0.02)
