"""The web app of ``envlex serve`` (FastAPI): one page and a small JSON API.

=========================================  ==================================================
``GET /``                                  the page: choose a home, type an instruction, run
``GET /api/homes``                         the bundled homes
``GET /api/examples``                      the VEIL-500 test examples, when the corpus is found
``POST /api/run``                          ``{"text", "home" | "environment" | "example"}`` →
                                           the object of ``envlex run --json`` + ``links``
``GET /api/runs/{id}/picture.svg``         before/after picture of a run
``GET /api/runs/{id}/files/{name}``        ``domain.pddl``, ``clause-NN.pddl`` / ``.plan`` /
                                           ``.pruned.pddl``
=========================================  ==================================================

Errors are ``{"error": message}``: 400 for bad input (the message the CLI gives for the same
problem), 404 for an unknown run or file, 413 for a body over 1 MB.
"""

from __future__ import annotations

import re
from importlib import resources
from typing import Any

from fastapi import FastAPI, Request
from fastapi.responses import HTMLResponse, JSONResponse, PlainTextResponse, Response
from starlette.concurrency import run_in_threadpool

from envlex.server.service import MAX_BODY, RequestError, RunService

_RUN_ID = re.compile(r"^[0-9a-f]{16}$")
_FILE = re.compile(r"^(domain\.pddl|clause-\d{2}\.(pddl|plan|pruned\.pddl))$")


def page_html() -> str:
    """The page (``page.html`` beside this module)."""
    return resources.files("envlex.server").joinpath("page.html").read_text(encoding="utf-8")


def create_app(service: RunService) -> FastAPI:
    """The FastAPI application around ``service``."""
    app = FastAPI(title="envlex", docs_url=None, redoc_url=None)
    page = page_html()

    def error(exc: RequestError) -> JSONResponse:
        return JSONResponse({"error": str(exc)}, status_code=exc.status)

    @app.get("/", response_class=HTMLResponse)
    def index() -> str:
        return page

    @app.get("/api/homes")
    def homes() -> dict[str, Any]:
        return service.homes_json()

    @app.get("/api/examples")
    def examples() -> dict[str, Any]:
        return service.examples_json()

    @app.post("/api/run")
    async def run(request: Request) -> Response:
        declared = request.headers.get("content-length", "")
        if declared.isdigit() and int(declared) > MAX_BODY:
            return error(RequestError(413, f"request body over {MAX_BODY} bytes (1 MB)"))
        body = bytearray()
        async for chunk in request.stream():  # a chunked body has no length: count it
            body += chunk
            if len(body) > MAX_BODY:
                return error(RequestError(413, f"request body over {MAX_BODY} bytes (1 MB)"))
        try:
            answer = await run_in_threadpool(service.run, bytes(body))
        except RequestError as exc:
            return error(exc)
        return JSONResponse(answer)

    def _checked(run_id: str) -> None:
        if not _RUN_ID.match(run_id):
            raise RequestError(404, f"no run {run_id!r}")

    @app.get("/api/runs/{run_id}/picture.svg")
    async def picture(run_id: str) -> Response:
        try:
            _checked(run_id)
            svg = await run_in_threadpool(service.picture, run_id)
        except RequestError as exc:
            return error(exc)
        return Response(svg, media_type="image/svg+xml")

    @app.get("/api/runs/{run_id}/files/{name}")
    def file(run_id: str, name: str) -> Response:
        try:
            _checked(run_id)
            if not _FILE.match(name):
                raise RequestError(404, f"no file {name!r}")
            text = service.file(run_id, name)
        except RequestError as exc:
            return error(exc)
        return PlainTextResponse(
            text, headers={"Content-Disposition": f'attachment; filename="{name}"'}
        )

    return app
