"""Stream an uploaded file to disk, stopping at a size limit, without buffering it.

FastAPI's UploadFile would receive the whole body before the route runs; here the request
stream is parsed as it arrives (python-multipart's push parser), so an oversized upload is
refused after at most the limit and the partial file is deleted. A raw body (Content-Type
application/octet-stream or model/stl) is accepted too, for `curl --data-binary`.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from fastapi import Request
from python_multipart.multipart import MultipartParser, parse_options_header

from service.problems import Problem

RAW_TYPES = ("application/octet-stream", "model/stl", "application/sla", "model/x.stl-binary",
             "model/x.stl-ascii")


@dataclass
class Upload:
    path: Path  # a temporary file; the caller renames or deletes it
    filename: str
    size: int


def too_large(limit: int) -> Problem:
    return Problem(413, f"the upload exceeds the limit of {limit} bytes", slug="too-large")


async def receive_file(request: Request, tmp_dir: Path, limit: int,
                       field: str = "file") -> Upload:
    length = request.headers.get("content-length")
    if length and length.isdigit() and int(length) > limit + 64 * 1024:  # multipart overhead
        raise too_large(limit)
    ctype, params = parse_options_header(request.headers.get("content-type", ""))
    ctype_s = ctype.decode("latin-1").lower()
    tmp_dir.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=".upload-", suffix=".part", dir=tmp_dir)
    path = Path(name)
    try:
        with os.fdopen(fd, "wb") as out:
            if ctype_s == "multipart/form-data":
                boundary = params.get(b"boundary")
                if not boundary:
                    raise Problem(400, "multipart body without a boundary")
                filename, size = await _multipart(request, out, boundary, limit, field)
            elif ctype_s in RAW_TYPES:
                filename, size = "upload.stl", await _raw(request, out, limit)
            else:
                raise Problem(415, "send the file as multipart/form-data (field 'file') or as "
                              "application/octet-stream", slug="unsupported-media-type")
        return Upload(path, filename, size)
    except BaseException:
        path.unlink(missing_ok=True)
        raise


async def _raw(request: Request, out: object, limit: int) -> int:
    size = 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            raise too_large(limit)
        out.write(chunk)  # type: ignore[attr-defined]
    return size


async def _multipart(request: Request, out: object, boundary: bytes, limit: int,
                     field: str) -> tuple[str, int]:
    state = {"size": 0, "header": b"", "headers": {}, "target": False, "found": False,
             "filename": ""}

    def on_part_begin() -> None:
        state["headers"] = {}

    def on_header_field(data: bytes, start: int, end: int) -> None:
        state["header"] = data[start:end].lower()

    def on_header_value(data: bytes, start: int, end: int) -> None:
        h = state["headers"]
        h[state["header"]] = h.get(state["header"], b"") + data[start:end]

    def on_headers_finished() -> None:
        disp, opts = parse_options_header(state["headers"].get(b"content-disposition", b""))
        is_target = opts.get(b"name", b"").decode("latin-1") == field and not state["found"]
        state["target"] = is_target
        if is_target:
            state["found"] = True
            state["filename"] = os.path.basename(
                opts.get(b"filename", b"upload.stl").decode("utf-8", "replace"))[:255]

    def on_part_data(data: bytes, start: int, end: int) -> None:
        if not state["target"]:
            return
        state["size"] += end - start
        if state["size"] > limit:
            raise too_large(limit)
        out.write(data[start:end])  # type: ignore[attr-defined]

    def on_part_end() -> None:
        state["target"] = False

    parser = MultipartParser(boundary, {
        "on_part_begin": on_part_begin,
        "on_header_field": on_header_field,
        "on_header_value": on_header_value,
        "on_headers_finished": on_headers_finished,
        "on_part_data": on_part_data,
        "on_part_end": on_part_end,
    })
    try:
        async for chunk in request.stream():
            parser.write(chunk)
        parser.finalize()
    except Problem:
        raise
    except Exception as exc:  # the parser's own errors: a malformed body
        raise Problem(400, f"malformed multipart body: {exc}") from None
    if not state["found"]:
        raise Problem(422, f"the multipart body has no '{field}' part", field=field,
                      slug="invalid-request")
    return state["filename"] or "upload.stl", state["size"]
