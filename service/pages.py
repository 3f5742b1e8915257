"""Browser pages: the job list (live progress over server-sent events, a form to start a job)
and a job page (images, scores, report, downloads).

Server-rendered Jinja2 HTML with one small script (service/static/runup.js) and one style
sheet, both served from here: the pages work offline, with no CDN. The pages only read; the
browser talks to the /v1 API for everything that changes state (submit via fetch, progress via
EventSource), so the API stays the one way in.
"""

from __future__ import annotations

import json
import math
import mimetypes
import re
from pathlib import Path
from typing import Any

from fastapi import APIRouter
from fastapi.responses import FileResponse, HTMLResponse, Response
from jinja2 import Environment, FileSystemLoader, select_autoescape

from service.auth import Owner
from service.deps import AppSettings, Store
from service.problems import Problem
from service.schemas import job_view
from worker import jobdirs
from worker.schema import SUCCEEDED

HERE = Path(__file__).resolve().parent
TEMPLATES = HERE / "templates"
STATIC = HERE / "static"
EXAMPLES = HERE.parent / "examples"

# Result files a job page offers beside result.h5 (which the API serves with Range/ETag):
# the XDMF index (save it next to result.h5 and ParaView opens the frames), the inundated
# area and the GeoTIFF of the inundation grids.
EXTRA_FILES = {  # name -> (path inside the result directory, media type)
    "result.xdmf": ("result.xdmf", "application/xml"),
    "inundation.geojson": ("inundation.geojson", "application/geo+json"),
    "inundation.tif": ("inundation.tif", "image/tiff"),
    "report.json": ("report.json", "application/json"),
    "frames.gif": ("images/frames.gif", "image/gif"),
}

# A scene small enough to finish in seconds: the form's default.
DEFAULT_SCENE: dict[str, Any] = {
    "version": 1,
    "name": "dam break 2-D (small)",
    "dimensions": 2,
    "domain": {"min": [0.0, 0.0], "max": [1.0, 0.5]},
    "fluid": {"boxes": [{"min": [0.0, 0.0], "max": [0.25, 0.25]}]},
    "dx": 0.025,
    "duration": 0.3,
    "outputs": {"frames": [0.0, 0.15, 0.3], "images": True},
}

router = APIRouter(include_in_schema=False)

_env = Environment(
    loader=FileSystemLoader(str(TEMPLATES)),
    autoescape=select_autoescape(["html"]),
    trim_blocks=True,
    lstrip_blocks=True,
)


def _number(v: Any, digits: int = 3) -> str:
    """Readable numbers for the report tables; None (a NaN in JSON) shows as a dash."""
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "–"
        if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
            return f"{v:.{digits}e}"
        return f"{v:.{digits}g}"
    return str(v)


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return ""
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


def _percent(fraction: float) -> str:
    """0.123 -> "12.3", 1.0 -> "100": the same text runup.js writes, so a bar's
    aria-valuenow reads the same whether the server or the script set it."""
    return f"{round(100.0 * fraction, 1):g}"


_env.filters["num"] = _number
_env.filters["percent"] = _percent
_env.filters["duration"] = _duration


_NUMBER_LIST = re.compile(r"\[\s+([-+\d.eE,\s]+?)\s+\]")


def pretty_json(obj: Any) -> str:
    """Indented JSON with short number lists kept on one line ("min": [0.0, 0.0])."""
    text = json.dumps(obj, indent=2)
    return _NUMBER_LIST.sub(
        lambda m: "[" + ", ".join(v.strip() for v in m[1].split(",")) + "]", text
    )


def _render(name: str, status: int = 200, **ctx: Any) -> HTMLResponse:
    html = _env.get_template(name).render(**ctx)
    return HTMLResponse(html, status_code=status)


def _examples(settings: Any) -> list[dict[str, Any]]:
    """Scenes for the form's picker: the demo scene `serve` preloaded (its terrains already
    uploaded, so the API accepts it), then examples/ scenes that need no terrain file (the API
    refuses server paths)."""
    out = []
    try:
        from service.demo import load_demo_scene

        demo = load_demo_scene(settings)
    except (ImportError, OSError, ValueError):
        demo = None
    if isinstance(demo, dict):
        out.append({"file": "demo", "name": str(demo.get("name", "demo")), "data": demo})
    for p in sorted(EXAMPLES.glob("*.json")) if EXAMPLES.is_dir() else []:
        try:
            data = json.loads(p.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(data, dict) and "dimensions" in data and not data.get("terrain"):
            out.append({"file": p.name, "name": str(data.get("name", p.stem)), "data": data})
    return out


@router.get("/", response_class=HTMLResponse)
def jobs_page(store: Store, settings: AppSettings, owner: Owner) -> HTMLResponse:
    rows, total = store.list_jobs(owner=owner, limit=100)
    jobs = [job_view(r, settings.jobs_dir) for r in rows]
    return _render(
        "jobs.html",
        title="Runup: jobs",
        jobs=jobs,
        total=total,
        default_scene=pretty_json(DEFAULT_SCENE),
        examples=_examples(settings),
    )


def _split_images(links: list[str]) -> tuple[list[dict], list[dict]]:
    """(frames, maps), each {src, name, caption}; frames in time order."""
    frames, maps = [], []
    for src in links:
        name = src.rsplit("/", 1)[-1].removesuffix(".png")
        item = {"src": src, "name": name, "caption": name.replace("_", " ")}
        (frames if name.startswith("frame_") else maps).append(item)
    order = ["max_depth", "max_speed", "max_momentum_flux"]

    def rank(m: dict) -> tuple:
        name = m["name"]
        if name in order:
            return (order.index(name), 0.0, name)
        # arrival_time_1cm, _10cm, _5mm...: by threshold, not alphabetically
        hit = re.fullmatch(r"arrival_time_(\d+)(cm|mm)", name)
        if hit:
            return (len(order), int(hit[1]) * (10 if hit[2] == "cm" else 1), name)
        return (len(order) + 1, 0.0, name)

    maps.sort(key=rank)
    return frames, maps


def _report(result: Path) -> dict[str, Any] | None:
    try:
        return json.loads((result / "report.json").read_text())
    except (OSError, ValueError):
        return None


def _scores(report: dict[str, Any] | None, result: Path) -> dict[str, Any] | None:
    """Scores from the report (top level or under "outputs"), else from result.h5."""
    if report:
        for holder in (report, report.get("outputs") or {}):
            if isinstance(holder, dict) and holder.get("scores"):
                return holder["scores"]
    h5 = result / "result.h5"
    if h5.is_file():
        try:
            import h5py

            with h5py.File(h5, "r") as f:
                if "scores" in f:
                    return json.loads(f["scores"].attrs["json"])
        except (OSError, KeyError, ValueError):
            return None
    return None


def _facts(report: dict[str, Any] | None) -> list[tuple[str, str]]:
    """The report's numbers and short strings as (label, value) rows; small dicts of numbers
    (particles, dt, ppe...) one level down become "particles fluid" and so on."""
    if not report:
        return []
    rows: list[tuple[str, str]] = []

    def add(label: str, v: Any, depth: int) -> None:
        if isinstance(v, int | float | bool) or v is None:
            rows.append((label, _number(v)))
        elif isinstance(v, str) and len(v) < 120:
            rows.append((label, v))
        elif isinstance(v, dict) and depth < 2 and 0 < len(v) <= 8:
            for k, sub in v.items():
                add(f"{label} {k}".replace("_", " "), sub, depth + 1)

    for k, v in report.items():
        if k in ("scene", "outputs", "scores", "phases_s", "wall_time_by_phase", "alpha"):
            continue  # shown elsewhere on the page, or too long for a table row
        add(k.replace("_", " "), v, 0)
    alpha = report.get("alpha")
    if isinstance(alpha, dict) and "value" in alpha:
        rows.append(("alpha", f"{_number(alpha['value'])} ({alpha.get('mode', '')})"))
    return rows


def _phases(report: dict[str, Any] | None) -> list[tuple[str, float, float]]:
    """Wall time by phase, (name, seconds, share), from whichever key the report uses."""
    if not report:
        return []
    for key in ("phases_s", "wall_time_by_phase", "phases", "wall_time", "timings"):
        v = report.get(key)
        if isinstance(v, dict) and v and all(isinstance(x, int | float) for x in v.values()):
            total = sum(v.values()) or 1.0
            return sorted(
                ((k, float(s), float(s) / total) for k, s in v.items()), key=lambda r: -r[1]
            )
    return []


@router.get("/jobs/{job_id}", response_class=HTMLResponse)
def job_page(job_id: str, store: Store, settings: AppSettings, owner: Owner) -> HTMLResponse:
    row = store.get_job(job_id, owner)
    if row is None:
        return _render("missing.html", status=404, title="No such job", job_id=job_id)
    job = job_view(row, settings.jobs_dir, with_scene=True)
    result = jobdirs.result_dir(settings.jobs_dir, job_id)
    frames, maps = _split_images(job.links.images)
    report = _report(result) if row["state"] == SUCCEEDED else None
    extras = []
    if row["state"] == SUCCEEDED:
        extras = [n for n, (rel, _) in EXTRA_FILES.items() if (result / rel).is_file()]
    return _render(
        "job.html",
        title=f"Runup: {job.name}",
        job=job,
        frames=frames,
        maps=maps,
        report=report,
        report_json=json.dumps(report, indent=2) if report is not None else None,
        facts=_facts(report),
        phases=_phases(report),
        scores=_scores(report, result) if row["state"] == SUCCEEDED else None,
        extras=extras,
        scene_json=pretty_json(job.scene) if job.scene else "",
    )


@router.get("/jobs/{job_id}/files/{name}")
def job_file(job_id: str, name: str, store: Store, settings: AppSettings, owner: Owner) -> Response:
    """The XDMF index, GeoJSON, GeoTIFF and report beside result.h5 (result.h5 itself and the
    PNGs come from the /v1 API)."""
    if name not in EXTRA_FILES:
        raise Problem(404, "no such file", slug="not-found")
    row = store.get_job(job_id, owner)
    if row is None or row["state"] != SUCCEEDED:
        raise Problem(404, "no such job result", slug="not-found")
    rel, media = EXTRA_FILES[name]
    path = jobdirs.result_dir(settings.jobs_dir, job_id) / rel
    if not path.is_file():
        raise Problem(404, f"the job has no {name}", slug="not-found")
    return FileResponse(path, media_type=media, filename=name)


_STATIC_NAME = re.compile(r"^[a-z0-9][a-z0-9_.-]*\.(css|js|svg|png)$")


@router.get("/static/{name}")
def static(name: str) -> Response:
    path = STATIC / name
    if not _STATIC_NAME.match(name) or not path.is_file():
        raise Problem(404, "no such file", slug="not-found")
    media = mimetypes.guess_type(name)[0] or "application/octet-stream"
    return FileResponse(path, media_type=media, headers={"Cache-Control": "max-age=300"})
