"""The `runup` command: serve, worker, submit, status, run, demo, estimate, terrain, bench."""

from __future__ import annotations

import argparse
import json
import logging
import os
import subprocess
import sys
from pathlib import Path

DEFAULT_URL = os.environ.get("RUNUP_URL", "http://127.0.0.1:8000")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")


# --- servers ---------------------------------------------------------------------------------
def cmd_serve(args: argparse.Namespace) -> int:
    """API + N embedded worker processes on one machine (SQLite unless a URL is set)."""
    import uvicorn

    from service.app import create_app
    from service.demo import preload_demo_terrain
    from service.settings import Settings

    _logging()
    overrides = {k: v for k, v in (("host", args.host), ("port", args.port),
                                    ("data_dir", args.data_dir)) if v is not None}
    settings = Settings(**overrides)
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, RUNUP_DATA_DIR=str(settings.data_dir.resolve()))
    if settings.database_url:
        env["RUNUP_DATABASE_URL"] = settings.database_url
    n_workers = settings.embedded_workers if args.workers is None else args.workers
    preload_demo_terrain(settings)
    workers = [
        subprocess.Popen([sys.executable, "-m", "worker", "--concurrency", "1"], env=env)
        for _ in range(n_workers)
    ]
    print(f"Runup on http://{settings.host}:{settings.port}/ with {n_workers} worker(s); "
          f"data in {settings.data_dir.resolve()}", flush=True)
    try:
        uvicorn.run(create_app(settings), host=settings.host, port=settings.port,
                    log_level="info")
    finally:
        for w in workers:
            w.terminate()  # workers put running jobs back in the queue and exit
        for w in workers:
            try:
                w.wait(30)
            except subprocess.TimeoutExpired:
                w.kill()
    return 0


def cmd_worker(args: argparse.Namespace) -> int:
    from worker.loop import run_worker
    from worker.settings import WorkerSettings

    _logging()
    run_worker(WorkerSettings(), args.concurrency)
    return 0


# --- HTTP clients ----------------------------------------------------------------------------
def cmd_submit(args: argparse.Namespace) -> int:
    from service.client import Client, load_json

    client = Client(args.url, args.api_key)
    job = client.submit(load_json(args.scene), args.idempotency_key)
    print(job["id"], flush=True)
    if not args.wait:
        return 0
    job = client.wait(job["id"], on_update=lambda j: print(
        f"{j['state']:>10} {100 * j['progress']:5.1f}%", file=sys.stderr, flush=True))
    print(json.dumps(job, indent=2))
    return 0 if job["state"] == "succeeded" else 1


def cmd_status(args: argparse.Namespace) -> int:
    from service.client import Client

    client = Client(args.url, args.api_key)
    if args.job:
        print(json.dumps(client.job(args.job), indent=2))
        return 0
    for j in client.jobs(args.limit)["items"]:
        eta = f"eta {j['eta_s']:.0f}s" if j["eta_s"] is not None else ""
        print(f"{j['id']}  {j['state']:>10} {100 * j['progress']:5.1f}%  {j['name']}  {eta}")
    return 0


# --- local runs ------------------------------------------------------------------------------
def run_scene(scene_data: dict | str, out: Path, max_particles: int | None) -> int:
    """engine.run in this process, with a progress bar in simulated seconds."""
    from tqdm import tqdm

    import engine
    from engine.progress import Progress
    from worker.eta import PaceEta

    scene = engine.load_scene(scene_data)
    out.mkdir(parents=True, exist_ok=True)
    bar = tqdm(total=scene.duration, unit="s", bar_format=(
        "{l_bar}{bar}| {n:.3f}/{total:.3f} s simulated [{elapsed}<{remaining}] {postfix}"))

    pace = PaceEta()

    def progress(p: Progress) -> None:
        bar.n = min(p.time, scene.duration)
        eta_s = p.eta_s if p.eta_s is not None else pace.eta(p.time, scene.duration)
        eta = f"{eta_s:.0f}s" if eta_s is not None else "?"
        bar.set_postfix_str(f"step {p.step}, eta {eta}", refresh=False)
        bar.refresh()

    try:
        result = engine.run(scene, out, progress=progress,
                            checkpoint_path=out / "checkpoint.h5", max_particles=max_particles)
    except engine.SceneError as exc:
        bar.close()
        print(f"scene error: {exc.field}: {exc.message}", file=sys.stderr)
        return 2
    except engine.SimulationError as exc:
        bar.close()
        print(f"simulation failed: {exc}", file=sys.stderr)
        return 1
    bar.n = scene.duration
    bar.close()
    # The run finished: nothing to resume (the engine stages frames beside the checkpoint).
    from engine.checkpoint import remove_checkpoint

    remove_checkpoint(out / "checkpoint.h5")
    for name, path in sorted(result.files.items()):
        print(f"{name}: {path}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    return run_scene(Path(args.scene).read_text(), Path(args.out), args.max_particles)


def _absolute_stl_paths(scene: dict, root: Path) -> dict:
    """The example scenes name their STL files relative to the repository root."""
    refs = [scene["terrain"]] if scene.get("terrain") else []
    refs += scene.get("structures", [])
    for ref in refs:
        if not Path(ref["stl"]).is_absolute() and (root / ref["stl"]).exists():
            ref["stl"] = str((root / ref["stl"]).resolve())
    return scene


def cmd_demo(args: argparse.Namespace) -> int:
    scenes = sorted(EXAMPLES.glob("*demo*.json"))
    if not scenes:
        print(f"no demo scene in {EXAMPLES} yet", file=sys.stderr)
        return 2
    scene = _absolute_stl_paths(json.loads(scenes[0].read_text()), EXAMPLES.parent)
    print(f"running {scenes[0].name} into {args.out}", flush=True)
    return run_scene(scene, Path(args.out), None)


def cmd_estimate(args: argparse.Namespace) -> int:
    import engine
    from service.estimates import estimate

    try:
        scene = engine.load_scene(Path(args.scene).read_text())
        est = estimate(scene)
    except (ValueError, engine.SceneError, engine.TerrainError) as exc:
        print(f"invalid scene: {exc}", file=sys.stderr)
        return 2
    print(f"particles     {est.particles:,} ({est.active_particles:,} in a step)")
    print(f"memory        {est.memory_bytes / 1e6:,.1f} MB")
    print(f"steps         {est.steps:,} (flow speed {est.flow_speed:.3g} m/s)")
    print(f"wall time     {est.wall_seconds:,.0f} s (cost model {est.cost_model})")
    band = est.error_band
    if band is not None and band["value"] is not None:
        print(f"error         {band['metric']} {band['value']:.3g} ({band['low']:.3g}-"
              f"{band['high']:.3g}) from {band['case']} at {band['resolution_label']} = "
              f"{band['resolution']:.3g}" + (" (extrapolated)" if band["extrapolated"] else ""))
    if est.unmeasured_effects:
        print(f"not in the cost model: {', '.join(est.unmeasured_effects)}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from service.accuracy import run

    return run(args)


def _add_bench(sub: argparse._SubParsersAction) -> None:
    from service.accuracy import add_arguments

    p = sub.add_parser("bench", help="benchmarks (accuracy against wall time)")
    kinds = p.add_subparsers(dest="bench", required=True)
    p = kinds.add_parser("accuracy", help="accuracy ladder, cost law, plots (docs/accuracy.md)")
    add_arguments(p)
    p.set_defaults(func=cmd_bench)


def _add_terrain(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("terrain", help="build terrains (STL) from DEM rasters or point clouds")
    try:
        from engine.terrain.commands import add_terrain_arguments, terrain_build_command
    except ImportError:
        p.set_defaults(func=lambda _a: (print("terrain tools are not installed yet",
                                              file=sys.stderr), 2)[1])
        return
    add_terrain_arguments(p)
    p.set_defaults(func=getattr(p, "_runup_func", None) or terrain_build_command)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="runup", description="Tsunami run-up simulations.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("serve", help="API + embedded workers on this machine")
    p.add_argument("--host")
    p.add_argument("--port", type=int)
    p.add_argument("--workers", type=int, help="worker processes (RUNUP_EMBEDDED_WORKERS)")
    p.add_argument("--data-dir", type=Path)
    p.set_defaults(func=cmd_serve)

    p = sub.add_parser("worker", help="run jobs from the queue (RUNUP_DATABASE_URL)")
    p.add_argument("--concurrency", type=int, default=1, help="jobs run at once")
    p.set_defaults(func=cmd_worker)

    for name, func, helptext in (("submit", cmd_submit, "submit a scene to a server"),
                                 ("status", cmd_status, "show jobs on a server")):
        p = sub.add_parser(name, help=helptext)
        p.add_argument("--url", default=DEFAULT_URL)
        p.add_argument("--api-key", default=os.environ.get("RUNUP_API_KEY"))
        if name == "submit":
            p.add_argument("scene", help="scene JSON file")
            p.add_argument("--wait", action="store_true", help="wait until the job finishes")
            p.add_argument("--idempotency-key")
        else:
            p.add_argument("job", nargs="?", help="a job id; without it, recent jobs")
            p.add_argument("--limit", type=int, default=20)
        p.set_defaults(func=func)

    p = sub.add_parser("run", help="run a scene here, without a server")
    p.add_argument("scene")
    p.add_argument("--out", required=True)
    p.add_argument("--max-particles", type=int)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("demo", help="run the demo scene from examples/")
    p.add_argument("--out", default="runs/demo")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("estimate", help="particles, memory and wall time of a scene")
    p.add_argument("scene")
    p.set_defaults(func=cmd_estimate)

    _add_terrain(sub)
    _add_bench(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # noqa: BLE001 - a CLI shows the reason, not a traceback
        from service.client import ApiError

        if isinstance(exc, ApiError | OSError | ValueError):
            print(f"runup: {exc}", file=sys.stderr)
            return 1
        raise


if __name__ == "__main__":
    sys.exit(main())
