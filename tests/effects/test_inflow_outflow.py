"""The inflow and open-side (outflow) effects: discharge, mass balance, input records."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest
from pydantic import ValidationError

from engine.effects.inflow import Inflow, _Record
from engine.errors import SceneError
from engine.neighbours import find_neighbours
from engine.particles import BUFFER, FLUID, build_particles
from engine.runner import run
from engine.scene import load_scene
from engine.simulation import Simulation, State
from engine.walls import wet_walls

G = 9.81


def _channel(**inflow) -> dict:
    """A dry 2-D channel, water entering at -x, leaving over the open end at +x."""
    return {
        "dimensions": 2, "domain": {"min": [0, 0], "max": [0.8, 0.3], "open_sides": ["+x"]},
        "dx": 0.02, "duration": 0.8, "time_step": {"cfl": 0.25},
        "effects": {"inflow": {"side": "-x", **inflow}},
        "outputs": {"images": False, "frames": [round(0.4 + 0.05 * k, 2) for k in range(9)]},
    }


def test_inflow_delivers_the_prescribed_discharge(tmp_path):
    # Supercritical stream (Froude 2) onto a dry bed: the discharge through a section half way
    # down the channel, once the front has passed, must be h u within 5 %. Hard for SPH: the
    # front of the stream is a thin free-surface tongue on a dry floor. (Before steps toward a
    # frame were evened out, a 3.6e-5 s step before a frame kicked the stream to 14 m/s.)
    h, u = 0.1, 2.0
    result = run(_channel(height=h, velocity=u), tmp_path)
    volume, x_section = 0.02**2, 0.4
    with h5py.File(result.files["result.h5"]) as f:
        t_diag = f["diagnostics/time"][:]
        removed = f["diagnostics/outflow_removed"][:]
        times, passed = [], []
        for g in f["frames"].values():
            fluid = g["kind"][:] == FLUID
            assert np.all(np.isfinite(g["position"][:])) and np.all(np.isfinite(g["pressure"][:]))
            downstream = np.count_nonzero(fluid & (g["position"][:, 0] > x_section))
            times.append(g.attrs["time"])
            passed.append((downstream + np.interp(g.attrs["time"], t_diag, removed)) * volume)
    order = np.argsort(times)
    late = np.asarray(times)[order] >= 0.45
    discharge = np.polyfit(np.asarray(times)[order][late], np.asarray(passed)[order][late], 1)[0]
    assert discharge == pytest.approx(h * u, rel=0.05)
    report = result.report
    assert report["effects"]["inflow"]["emitted_particles"] > 0
    assert report["effects"]["outflow"]["removed_particles"] > 0
    # Speed bound: the stream plus the dam-break front speed 2 sqrt(g h) (Ritter), doubled.
    assert report["max_speed"] < 2 * (u + 2 * math.sqrt(G * h))
    assert report["watchdog"]["rollbacks"] == 0


def test_open_side_drains_a_tank_and_keeps_the_mass_balance():
    # A still tank whose +x side is open: the water falls out over the edge. Every particle
    # that left is counted as removed; none is lost otherwise, none passes a closed wall.
    scene = load_scene({
        "dimensions": 2, "domain": {"min": [0, 0], "max": [0.4, 0.2], "open_sides": ["+x"]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [0.4, 0.08]}]},
        "dx": 0.01, "duration": 0.5, "alpha": 0.0, "time_step": {"cfl": 0.25}})
    particles = build_particles(scene)
    n0 = particles.n_fluid
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    while sim.state.time < scene.duration:
        values = sim.step().values
        assert values["n_outside"] == 0
        assert math.isfinite(values["max_speed"])
        assert values["max_speed"] < 3 * math.sqrt(2 * G * 0.08)
    st = sim.state
    removed = st.effects["outflow"]["removed"]
    assert removed > 0.1 * n0  # a 0.08 m deep tank loses well over 10 % in 0.5 s
    assert np.count_nonzero(st.kind == FLUID) + removed == n0
    assert np.all(st.position[st.kind == FLUID, 0] <= 0.4)


def test_buffer_is_rebuilt_from_time_alone():
    # With its velocity given, the buffer at time t depends on t only: s(t) is the record's.
    scene = load_scene(_channel(height=0.1, velocity=2.0))
    particles = build_particles(scene)
    inflow = Inflow(scene, particles)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles,
                     effects=[inflow])
    buffer0 = sim.state.position[sim.state.kind == BUFFER]
    # A paddle of full kernel width to the domain's top (0.3 m / 0.02 m levels); 0.1 m / 0.02 m
    # of them under the surface.
    assert len(buffer0) == 15 * scene.wall_layers
    assert np.count_nonzero(buffer0[:, 1] < 0.1) == 5 * scene.wall_layers
    assert np.all(buffer0[:, 0] < 0) and np.all(buffer0[:, 0] >= -scene.support)
    s = inflow.record.travelled(0.013)
    assert s == pytest.approx(2.0 * 0.013, rel=1e-9)
    cols = inflow._columns(s)
    xi = s - (cols + 0.5) * scene.dx
    assert np.all((xi < 0) & (xi >= -scene.support - 1e-12))



def test_buffer_fills_to_the_level_the_lattice_holds():
    # Water 5.4 dx deep stands in 5 rows. The buffer's surface is taken from that level (5 dx),
    # not from the scene's 5.4 dx: a 4 mm (0.2 dx) wave keeps it at 5 rows, where a buffer
    # filled to 5.4 dx + 0.2 dx would push a sixth row (centre 5.5 dx) into 5-row water.
    dx = 0.02
    scene = load_scene({
        "dimensions": 2, "domain": {"min": [0, 0], "max": [0.8, 0.3]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [0.8, 5.4 * dx]}]},
        "still_water_level": 5.4 * dx, "dx": dx, "duration": 0.1,
        "effects": {"inflow": {"side": "-x", "height": 0.004, "velocity": 0.0}}})
    particles = build_particles(scene)
    inflow = Inflow(scene, particles)
    emitted = inflow._particles(np.arange(3), 0.0, inflow.record.eta(0.0))  # a column's rows
    rows = np.unique(np.round(emitted[:, 1] / dx - 0.5))
    assert rows.tolist() == list(range(5))
    water_rows = np.unique(np.round(particles.position[particles.kind == FLUID, 1] / dx - 0.5))
    assert water_rows.tolist() == rows.tolist()


def test_a_piston_is_a_paddle_to_the_top_and_its_rows_over_the_water_are_dry():
    # With the velocity given the buffer is a piston: its columns go on over the water to the
    # domain's top, so that a wave coming back does not spill over it; those rows are dry
    # walls (engine.walls: a spacing or more above the water next to them), so water at rest
    # does not see them. Given the surface alone, the buffer stops at the surface.
    dx = 0.02
    base = {"dimensions": 2, "domain": {"min": [0, 0], "max": [0.8, 0.3]},
            "fluid": {"boxes": [{"min": [0, 0], "max": [0.8, 0.1]}]}, "still_water_level": 0.1,
            "dx": dx, "duration": 0.1}
    piston = load_scene({**base, "effects": {"inflow": {"side": "-x", "series": [
        [0, 0, 0], [1, 0, 0]]}}})
    particles = build_particles(piston)
    sim = Simulation(piston, State.at_rest(particles), alpha=0.0, particles=particles)
    buffer = sim.state.kind == BUFFER
    levels = np.unique(np.round(sim.state.position[buffer, 1] / dx - 0.5))
    assert levels.tolist() == list(range(15))
    n = len(sim.state.kind)
    nbrs = find_neighbours(sim.state.position[:n], sim.grid, sim.h, sim.mass,
                           sim.state.kind[:n] != FLUID)
    wet = wet_walls(sim.state.position[:n], sim.state.kind[:n] == FLUID, nbrs.indptr, nbrs.nbr,
                    sim.wet_reach, sim.down, sim.wet_ramp)
    over = buffer[:n] & (sim.state.position[:n, 1] > 0.1 + dx)
    assert over.any() and not wet[over].any()
    surface_only = load_scene({**base, "effects": {"inflow": {"side": "-x", "series": [
        [0, 0], [1, 0]]}}})
    particles = build_particles(surface_only)
    sim = Simulation(surface_only, State.at_rest(particles), alpha=0.0, particles=particles)
    assert sim.state.position[sim.state.kind == BUFFER, 1].max() < 0.1

def test_input_records_follow_long_wave_theory(tmp_path):
    base = {"dimensions": 2, "domain": {"min": [0, 0], "max": [2, 0.4]},
            "fluid": {"boxes": [{"min": [0, 0], "max": [2, 0.2]}]}, "still_water_level": 0.2,
            "dx": 0.02, "duration": 1.0}
    a, d = 0.02, 0.2
    sol = _Record(load_scene({**base, "effects": {"inflow": {
        "side": "-x", "solitary": {"amplitude": a, "depth": d, "crest_time": 0.5}}}}), d)
    c = math.sqrt(G * (d + a))
    assert sol.eta(0.5) == pytest.approx(a)
    assert sol.u(0.5) == pytest.approx(c * a / (d + a))
    k = math.sqrt(3 * a / (4 * d**3))
    assert sol.eta(0.7) == pytest.approx(a / math.cosh(k * c * 0.2) ** 2)
    table = tmp_path / "wave.txt"
    table.write_text("# t eta\n0 0\n1 0.01\n")
    rec = _Record(load_scene({**base, "effects": {"inflow": {"side": "-x",
                                                             "file": str(table)}}}), d)
    assert rec.eta(0.5) == pytest.approx(0.005)
    assert rec.u(0.5) == pytest.approx(2 * (math.sqrt(G * 0.205) - math.sqrt(G * 0.2)))
    # s(t) integrates u(t): u grows linearly to 0.01-level speed, s ~ the trapezoid
    assert rec.travelled(1.0) == pytest.approx(np.trapezoid(
        [rec.u(t) for t in np.linspace(0, 1, 2001)], dx=1 / 2000), rel=1e-4)


def test_inflow_series_file_errors_name_the_field(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("0 0\n1 x\n")
    scene = load_scene({"dimensions": 2, "domain": {"min": [0, 0], "max": [1, 0.3]},
                        "dx": 0.02, "duration": 0.1,
                        "effects": {"inflow": {"side": "-x", "file": str(bad)}}})
    with pytest.raises(SceneError) as err:
        Inflow(scene, None)
    assert err.value.field == "effects.inflow.file"
    backwards = tmp_path / "back.txt"
    backwards.write_text("1 0\n0 0.1\n")
    scene = load_scene({**scene.model_dump(), "effects": {"inflow": {"side": "-x",
                                                                     "file": str(backwards)}}})
    with pytest.raises(SceneError, match="times must increase"):
        Inflow(scene, None)


@pytest.mark.parametrize(("inflow", "message"), [
    ({"side": "-x", "height": 0.1}, "both 'height' and 'velocity'"),
    ({"side": "-x", "height": 0.1, "velocity": 1, "series": [[0, 0], [1, 0]]}, "exactly one"),
    ({"side": "-x", "series": [[0, 0], [0, 1]]}, "times must increase"),
    ({"side": "-x", "series": [[0, 0, 0], [1, 0]]}, "every row"),
    ({"side": "+x", "height": 0.1, "velocity": 1}, "cannot also be open"),
])
def test_bad_inflow_is_refused_with_the_field(inflow, message):
    with pytest.raises(ValidationError, match=message):
        load_scene({"dimensions": 2,
                    "domain": {"min": [0, 0], "max": [1, 0.3], "open_sides": ["+x"]},
                    "dx": 0.02, "duration": 0.1, "effects": {"inflow": inflow}})


def test_no_column_is_emitted_twice():
    # At 0.4 dx per step the travelled distance of one step's end and the next step's start
    # differ by rounding; emission counts columns, so no two particles ever coincide.
    scene = load_scene({
        "dimensions": 2, "domain": {"min": [0, 0], "max": [0.3, 0.2], "open_sides": ["+x"]},
        "dx": 0.005, "duration": 0.05, "time_step": {"cfl": 0.25, "max": 0.002},
        "alpha": 0.0, "effects": {"inflow": {"side": "-x", "height": 0.06, "velocity": 1.0}}})
    particles = build_particles(scene)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    for _ in range(12):
        sim.step()
        fluid = sim.state.position[sim.state.kind == FLUID]
        if len(fluid) > 1:
            gaps = np.linalg.norm(fluid[:, None] - fluid[None], axis=2)
            np.fill_diagonal(gaps, np.inf)
            assert gaps.min() > 0.5 * scene.dx
    # 12 levels below 0.06 m; columns c = 0, 1, ... cross when s = (c + 1/2) dx
    columns = int(np.floor(1.0 * sim.state.time / scene.dx - 0.5)) + 1
    assert sim.state.effects["inflow"]["emitted"] == 12 * columns


@pytest.mark.parametrize("dx", [0.025, 0.0125])
def test_water_follows_the_buffer_out_of_a_trough(dx):
    # A still tank whose -x side is a wave maker drawing back: eta falls to -4 mm, so the
    # buffer withdraws at the long-wave speed (3.4 cm/s) and columns re-enter it in 1.5 s.
    # The water must follow, at about the buffer's own speed. Re-entering columns taken in
    # one particle at a time as the water crossed the side kicked it to 1.08 m/s at dx 0.025 m;
    # re-filled on the lattice next to the water, 0.32 m/s (11 m/s at 0.0125 m over 3 s); held
    # (the water in the slot becomes the column), 0.04 m/s at both.
    d = 0.135
    scene = load_scene({
        "dimensions": 2, "domain": {"min": [0, 0], "max": [1.0, 0.3]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [1.0, d]}]}, "still_water_level": d,
        "dx": dx, "duration": 1.5, "alpha": 0.0, "time_step": {"cfl": 0.25},
        "effects": {"inflow": {"side": "-x", "series": [[0, 0], [0.3, -0.004], [10, -0.004]]}}})
    particles = build_particles(scene)
    n0 = particles.n_fluid
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    fastest = 0.0
    while sim.state.time < scene.duration:
        values = sim.step().values
        fastest = max(fastest, values["max_speed"])
        assert values["density_error_max"] < 0.2
    withdrawal = abs(Inflow(scene, particles).record.u(1.0))
    assert withdrawal == pytest.approx(0.034, abs=0.002)
    assert fastest < 2 * withdrawal
    mine = sim.state.effects["inflow"]
    assert mine["emitted"] == 0 and mine["absorbed"] > 0 and mine["held"]
    assert np.count_nonzero(sim.state.kind == FLUID) + mine["absorbed"] == n0
    # The water's edge has followed the buffer: within a spacing and a half of its
    # innermost column (the buffer has withdrawn 4.7 cm).
    st = sim.state
    edge = st.position[st.kind == FLUID, 0].min()
    assert edge - st.position[st.kind == BUFFER, 0].max() < 1.5 * dx


def test_held_columns_are_emitted_again_when_the_wave_returns():
    # A trough (-4 mm) and then a crest (+4 mm): the columns held in the trough go back into
    # the domain as fluid when the buffer advances, and every particle is accounted for.
    d, dx = 0.135, 0.025
    scene = load_scene({
        "dimensions": 2, "domain": {"min": [0, 0], "max": [1.0, 0.3]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [1.0, d]}]}, "still_water_level": d,
        "dx": dx, "duration": 3.0, "alpha": 0.0, "time_step": {"cfl": 0.25},
        "effects": {"inflow": {"side": "-x", "series": [[0, 0], [0.3, -0.004], [1.2, -0.004],
                                                        [1.5, 0.004], [10, 0.004]]}}})
    particles = build_particles(scene)
    n0 = particles.n_fluid
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    held_idents = set()
    fastest = 0.0
    while sim.state.time < scene.duration:
        fastest = max(fastest, sim.step().values["max_speed"])
        st = sim.state
        held_idents |= set(st.ident[(st.kind == BUFFER) & (st.ident >= 0)].tolist())
    st, mine = sim.state, sim.state.effects["inflow"]
    assert held_idents and not mine["held"]  # held in the trough, all emitted by the crest
    assert held_idents <= set(st.ident[st.kind == FLUID].tolist())
    assert np.count_nonzero(st.kind == FLUID) == n0 + mine["emitted"] - mine["absorbed"]
    assert fastest < 0.2 * math.sqrt(G * d)
