"""Optional API keys: when RUNUP_API_KEYS is set every route but /healthz needs one.

A pure ASGI middleware, so the check also covers /docs, /openapi.json and pages routers.
A key's jobs and terrains belong to it: the owner stored with them is a hash of the key, so
the database never holds the keys themselves.
"""

from __future__ import annotations

import hashlib
import hmac
import json
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import APIKeyHeader
from starlette.types import ASGIApp, Receive, Scope, Send

HEADER = "x-api-key"
COOKIE = "runup_api_key"  # lets a browser page carry the key
OPEN_PATHS = ("/healthz",)


def owner_of(key: str) -> str:
    return hashlib.sha256(key.encode()).hexdigest()[:32]


class ApiKeyMiddleware:
    def __init__(self, app: ASGIApp, keys: list[str]) -> None:
        self.app = app
        self.keys = [k.encode() for k in keys]

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        scope.setdefault("state", {})
        if not self.keys:
            scope["state"]["owner"] = ""
            await self.app(scope, receive, send)
            return
        if scope["path"] in OPEN_PATHS:
            scope["state"]["owner"] = None
            await self.app(scope, receive, send)
            return
        key = _key_from(scope)
        if key is None:
            await _deny(send, 401, "an X-API-Key header is required", scope["path"])
            return
        if not any(hmac.compare_digest(key, k) for k in self.keys):
            await _deny(send, 403, "the API key is not valid", scope["path"])
            return
        scope["state"]["owner"] = owner_of(key.decode("latin-1"))
        await self.app(scope, receive, send)


def _key_from(scope: Scope) -> bytes | None:
    cookie = None
    for name, value in scope.get("headers", []):
        if name == b"x-api-key":
            return value
        if name == b"cookie":
            for part in value.split(b";"):
                k, _, v = part.strip().partition(b"=")
                if k == COOKIE.encode():
                    cookie = v
    return cookie


async def _deny(send: Send, status: int, detail: str, path: str) -> None:
    body = json.dumps({
        "type": "about:blank",
        "title": "Unauthorized" if status == 401 else "Forbidden",
        "status": status,
        "detail": detail,
        "instance": path,
    }).encode()
    headers = [(b"content-type", b"application/problem+json"),
               (b"content-length", str(len(body)).encode())]
    if status == 401:
        headers.append((b"www-authenticate", b'ApiKey header="X-API-Key"'))
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})


# Declared so that OpenAPI documents the header; the middleware does the checking.
_api_key_header = APIKeyHeader(name="X-API-Key", auto_error=False)


async def current_owner(
    request: Request, _key: Annotated[str | None, Depends(_api_key_header)]
) -> str:
    owner = getattr(request.state, "owner", "")
    return owner or ""


Owner = Annotated[str, Depends(current_owner)]
