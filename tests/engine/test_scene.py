"""Bad scenes are refused with a message that names the field."""

import pytest
from pydantic import ValidationError

from engine import SceneError, load_scene
from engine.particles import build_particles, estimate_particle_count

from .conftest import tank


def field_errors(data: dict) -> list[tuple[str, str]]:
    with pytest.raises(ValidationError) as info:
        load_scene(data)
    return [(".".join(str(x) for x in e["loc"]), e["msg"]) for e in info.value.errors()]


def test_issue_example_is_valid() -> None:
    scene = load_scene({
        "version": 1, "name": "dam-break-2d", "dimensions": 2,
        "domain": {"min": [0, 0], "max": [0.2286, 0.15]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [0.05715, 0.1143]}]},
        "dx": 0.0014, "duration": 0.3, "time_step": {"cfl": 0.25, "max": 0.001},
        "alpha": "auto", "effects": {"viscosity": {"model": "laminar", "nu": 1e-6}},
        "outputs": {"frames": [0.0, 0.1, 0.2, 0.3]}})
    assert scene.wall_layers == 3 and scene.nu == 1e-6


def test_negative_spacing_names_dx() -> None:
    errors = field_errors(tank(2, dx=-0.01))
    assert errors[0][0] == "dx" and "greater than 0" in errors[0][1]


def test_zero_duration_names_duration() -> None:
    assert field_errors(tank(2, duration=0))[0][0] == "duration"


def test_unknown_field_is_refused() -> None:
    errors = field_errors(tank(2, colour="blue"))
    assert errors[0][0] == "colour" and "Extra inputs" in errors[0][1]


def test_fluid_outside_domain() -> None:
    data = tank(2)
    data["fluid"]["boxes"][0]["max"] = [5.0, 0.05]
    assert "fluid.boxes[0] lies (partly) outside the domain" in field_errors(data)[0][1]


def test_alpha_out_of_range() -> None:
    errors = field_errors(tank(2, alpha=1.5))
    assert errors[0][0].startswith("alpha")


def test_wrong_vector_length() -> None:
    data = tank(3)
    data["fluid"]["boxes"][0]["min"] = [0.0, 0.0]
    assert any("min and max must have the same number" in m for _, m in field_errors(data))


def test_fixed_and_adaptive_step_together() -> None:
    errors = field_errors(tank(2, time_step={"dt": 0.001, "cfl": 0.2}))
    assert "either a fixed 'dt' or an adaptive 'cfl'" in errors[0][1]


def test_particle_limit_names_dx_and_allocates_nothing() -> None:
    scene = load_scene(tank(3, width=100.0, depth=50.0, dx=0.01))
    assert estimate_particle_count(scene) > 10**9
    with pytest.raises(SceneError) as info:
        build_particles(scene, max_particles=1_000_000)
    assert info.value.field == "dx" and "over the limit of 1,000,000" in str(info.value)


def test_fluid_inside_obstacle_only() -> None:
    data = tank(2)
    data["obstacles"] = {"boxes": [{"min": [0.0, 0.0], "max": [0.1, 0.05]}]}
    with pytest.raises(SceneError, match="no fluid particles were created"):
        build_particles(load_scene(data))
