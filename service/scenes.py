"""From a submitted scene to the job spec a worker runs: terrain ids resolved, limits checked.

A scene names an uploaded terrain by its id (`terrain.stl: "<id>"`); the worker needs the
stored file, so the id is replaced by its path here. Arbitrary server paths are refused: the
API must not read files it did not receive.
"""

from __future__ import annotations

from engine.errors import SceneError, TerrainError
from engine.scene import Scene
from service.estimates import particle_count
from service.problems import Problem
from service.settings import Settings
from worker.store import JobStore


def scene_problem(field: str, message: str) -> Problem:
    return Problem(422, f"{field}: {message}", slug="invalid-scene", field=field,
                   errors=[{"field": field, "message": message}])


def resolve_terrains(scene: Scene, store: JobStore, owner: str) -> Scene:
    def path_of(ref: str, field: str) -> str:
        row = store.get_terrain(ref, owner)
        if row is None:
            raise scene_problem(field, f"no uploaded terrain has the id {ref!r} "
                                "(upload it with POST /v1/terrains)")
        return row["path"]

    inflow = scene.effects.inflow
    if inflow is not None and inflow.file is not None:
        raise scene_problem("effects.inflow.file", "a server file cannot be named over the API; "
                            "give the record's rows as effects.inflow.series")
    changes: dict = {}
    if scene.terrain is not None:
        changes["terrain"] = scene.terrain.model_copy(
            update={"stl": path_of(scene.terrain.stl, "terrain.stl")})
    if scene.structures:
        changes["structures"] = [
            s.model_copy(update={"stl": path_of(s.stl, f"structures[{i}].stl")})
            for i, s in enumerate(scene.structures)
        ]
    return scene.model_copy(update=changes) if changes else scene


def check_limits(scene: Scene, settings: Settings) -> int:
    """The particle count; raises a 422 problem when a limit is exceeded."""
    if scene.duration > settings.max_duration:
        raise scene_problem("duration", f"{scene.duration:g} s exceeds the limit of "
                            f"{settings.max_duration:g} s")
    try:
        n = particle_count(scene)
    except SceneError as exc:
        raise scene_problem(exc.field, exc.message) from None
    except TerrainError as exc:
        raise scene_problem("terrain.stl", str(exc)) from None
    if n > settings.max_particles:
        raise scene_problem("dx", f"the scene needs about {n:,} particles, over the limit of "
                            f"{settings.max_particles:,}; increase dx or shrink the domain")
    return n


def prepare(scene: Scene, store: JobStore, owner: str, settings: Settings) -> Scene:
    resolved = resolve_terrains(scene, store, owner)
    check_limits(resolved, settings)
    return resolved
