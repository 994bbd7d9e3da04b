"""``envlex serve``: the JSON API against ``envlex run --json``, bad input, limits, time-outs,
and concurrent requests over real HTTP."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from envlex.config import PROJECT_ROOT, load_config
from envlex.pipeline import Pipeline, format_report
from envlex.server import MAX_BODY, RunService, create_app

DEMO = PROJECT_ROOT / "data" / "demo"
KETTLE = "Fill the kettle with water and put it on the stove"
VOLATILE = ("timings", "planner_stats", "links", "environment", "model")


@pytest.fixture(scope="module")
def client(demo_model_file, tmp_path_factory):  # type: ignore[no-untyped-def]
    work = tmp_path_factory.mktemp("api")
    config = load_config(None, {"planner": {"cache_dir": str(work / "plans")}})
    pipe = Pipeline.from_config(config, model=demo_model_file)
    return TestClient(create_app(RunService(pipe)))


def cli_run(model: Path, work: Path, *args: str) -> subprocess.CompletedProcess[str]:
    cfg = work / "envlex.toml"
    cfg.write_text(f'[planner]\ncache_dir = "{work / "plans"}"\n')
    return subprocess.run(
        [sys.executable, "-m", "envlex", "--config", str(cfg), "run", "--model", str(model), *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=work,
    )


def stable(answer: dict) -> dict:  # type: ignore[type-arg]
    return {k: v for k, v in answer.items() if k not in VOLATILE}


def test_homes_and_page(client) -> None:
    homes = client.get("/api/homes").json()["homes"]
    assert [h["name"] for h in homes] == ["env-flat", "env-home", "env-studio"]
    assert homes[1]["objects"] == 38
    page = client.get("/")
    assert page.status_code == 200 and '<textarea id="text"' in page.text


def test_run_answers_what_envlex_run_json_prints(client, demo_model_file, tmp_path) -> None:
    res = client.post("/api/run", json={"text": KETTLE, "home": "env-home"})
    assert res.status_code == 200, res.text
    answer = res.json()
    cli = cli_run(
        demo_model_file, tmp_path, "--env", str(DEMO / "env-home.json"), "--text", KETTLE, "--json"
    )
    assert cli.returncode == 0, cli.stderr
    printed = json.loads(cli.stdout)
    assert set(answer) == set(printed) | {"links"}
    assert stable(answer) == stable(printed)
    assert answer["actions"] and answer["clauses"][0]["postcondition"]
    assert answer["environment"]["source"] == "bundled home env-home"
    statuses = [o["status"] for o in answer["clauses"][0]["planner_outcomes"]]
    assert len(statuses) == answer["clauses"][0]["planner_calls"] and "solved" in statuses


def test_run_links_give_picture_and_pddl(client) -> None:
    answer = client.post("/api/run", json={"text": KETTLE, "home": "env-home"}).json()
    links = answer["links"]
    svg = client.get(links["picture"])
    assert svg.status_code == 200 and svg.headers["content-type"].startswith("image/svg+xml")
    assert "Kettle" in svg.text and 'class="node obj added' in svg.text
    assert "(define (domain household)" in client.get(links["domain"]).text.lower()
    first = links["clauses"][0]
    problem = client.get(first["problem"]).text
    assert "(:goal" in problem and answer["clauses"][0]["postcondition"] in problem
    plan = client.get(first["plan"]).text.splitlines()
    assert plan == [f"({a.lower()})" for a in answer["clauses"][0]["plan"]]
    pruned = client.get(first["pruned_problem"]).text  # the demo home has more than the goal
    assert "planner got first" in pruned and pruned.count("(:goal") == 1
    assert client.get(links["domain"].replace("domain.pddl", "..%2Fenvlex.toml")).status_code == 404
    assert client.get("/api/runs/0123456789abcdef/picture.svg").status_code == 404


def test_uploaded_environment_is_checked_like_a_file(client, demo_model_file, tmp_path) -> None:
    doc = json.loads((DEMO / "env-flat.json").read_text())
    doc["objects"][0]["affordances"].append("IsFlyable")
    bad = tmp_path / "env.json"
    bad.write_text(json.dumps(doc))
    cli = cli_run(demo_model_file, tmp_path, "--env", str(bad), "--text", "take the mug")
    assert cli.returncode == 2
    located = cli.stderr.strip().split(f"{bad}: ", 1)[1]
    assert located.startswith("objects[0] (")
    for env in (doc, json.dumps(doc)):  # an object, or the file's text
        res = client.post("/api/run", json={"text": "take the mug", "environment": env})
        assert res.status_code == 400
        assert res.json()["error"] == f"environment: {located}"
    broken = tmp_path / "broken.json"
    broken.write_text('{\n  "objects": ["Mug_1"]\n  "relations": []\n}\n')
    cli = cli_run(demo_model_file, tmp_path, "--env", str(broken), "--text", "take the mug")
    located = cli.stderr.strip().split(f"{broken}:", 1)[1]
    res = client.post("/api/run", json={"text": "t", "environment": broken.read_text()})
    assert res.status_code == 400 and res.json()["error"] == f"environment:{located}"
    good = client.post(
        "/api/run",
        json={
            "text": "take the mug",
            "environment": json.dumps(json.loads((DEMO / "env-flat.json").read_text())),
        },
    )
    assert (
        good.status_code == 200 and good.json()["environment"]["source"] == "uploaded environment"
    )


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (b'{"text": "x", "home": }', "request body:1: invalid JSON"),
        (b'["text"]', "request body: must be one JSON object"),
        (b'{"text": "x", "home": "env-home", "path": "/etc"}', "unknown field 'path'"),
        (b'{"home": "env-home"}', "text: missing"),
        (b'{"text": "  ", "home": "env-home"}', "the instruction text is empty"),
        (b'{"text": "x"}', "give exactly one of 'home'"),
        (b'{"text": "x", "home": "env-home", "environment": {}}', "got home, environment"),
        (b'{"text": "x", "home": "../../envlex.toml"}', "home: unknown home '../../envlex.toml'"),
        (b'{"text": "x", "home": "env-home.json"}', "(known: env-flat, env-home, env-studio)"),
    ],
)
def test_bad_requests_are_400_with_a_message(client, body, message) -> None:
    res = client.post("/api/run", content=body, headers={"content-type": "application/json"})
    assert res.status_code == 400 and message in res.json()["error"]


def test_bodies_over_one_megabyte_are_refused(client) -> None:
    big = b'{"text": "' + b"a" * MAX_BODY + b'", "home": "env-home"}'
    res = client.post("/api/run", content=big)
    assert res.status_code == 413 and "1 MB" in res.json()["error"]

    def chunks():  # no Content-Length: the server must count
        for _ in range(0, len(big), 65536):
            yield big[:65536]

    res = client.post("/api/run", content=chunks())
    assert res.status_code == 413
    assert (
        client.post("/api/run", json={"text": "take the mug", "home": "env-flat"}).status_code
        == 200
    )


def test_planner_timeouts_are_reported_per_clause(demo_model_file, tmp_path) -> None:
    """A planner that never answers: each call ends at the time-out, the request answers, and
    each clause says its planner timed out."""
    config = load_config(
        None,
        {
            "planner": {
                "name": "command",
                "timeout": 0.5,
                "cache_dir": str(tmp_path / "plans"),
                "command": {"argv": ["sh", "-c", "sleep 30", "sh", "{domain}", "{problem}"]},
            }
        },
    )
    pipe = Pipeline.from_config(config, model=demo_model_file)
    client = TestClient(create_app(RunService(pipe)))
    start = time.perf_counter()
    res = client.post(
        "/api/run", json={"text": "take the mug and put it on the table", "home": "env-home"}
    )
    took = time.perf_counter() - start
    assert res.status_code == 200
    clauses = res.json()["clauses"]
    assert len(clauses) == 2
    calls = sum(c["planner_calls"] for c in clauses)
    assert calls >= 2 and took < calls * 0.5 + 30  # bounded by the time-outs, not hung
    for c in clauses:
        assert not c["grounded"]
        assert [o["status"] for o in c["planner_outcomes"]] == ["timeout"] * c["planner_calls"]
    rep = pipe.run(
        "take the mug", RunService(pipe).homes["env-home"].env, system=pipe.system()
    )
    assert "planner timed out on" in format_report(rep)


# --------------------------------------------------------------------------- real HTTP

TEXTS = [
    ("env-flat", "Pick up the plate and put it on the snack table."),
    ("env-flat", "Switch on the television."),
    ("env-home", KETTLE),
    ("env-home", "Open the fridge, get the coke and bring it to the coffee table."),
    ("env-flat", "Fill the kettle with water, then place it on the stove and turn it on."),
    ("env-studio", "take the mug"),
    ("env-home", "Switch on the television."),
    ("env-flat", "Drizzle some chocolate syrup over the plate."),
]


def post(url: str, home: str, text: str) -> dict:  # type: ignore[type-arg]
    req = urllib.request.Request(
        f"{url}/api/run",
        data=json.dumps({"text": text, "home": home}).encode(),
        headers={"Content-Type": "application/json"},
    )
    with urllib.request.urlopen(req, timeout=300) as res:
        return json.loads(res.read())


def cache_files(plans: Path) -> dict[str, str]:
    return {
        str(p.relative_to(plans)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(plans.rglob("*.json"))
    }


def test_concurrent_requests_answer_as_sequential_ones(served) -> None:
    sequential = [stable(post(served.url, h, t)) for h, t in TEXTS]
    before = cache_files(served.plans)
    assert before, "the sequential requests wrote plans to the cache"
    for f in served.plans.rglob("*.json"):
        json.loads(f.read_text())
    with ThreadPoolExecutor(max_workers=8) as pool:
        answers = list(pool.map(lambda ht: post(served.url, *ht), TEXTS))
    assert [stable(a) for a in answers] == sequential
    assert len({a["links"]["run"] for a in answers}) == 8
    assert cache_files(served.plans) == before  # intact: every plan came from it, none rewritten
    for f in served.plans.rglob("*.json"):
        json.loads(f.read_text())


def test_http_errors(served) -> None:
    with pytest.raises(urllib.error.HTTPError) as err:
        post(served.url, "nowhere", "take the mug")
    assert err.value.code == 400
    assert "unknown home 'nowhere'" in json.loads(err.value.read())["error"]


def test_serve_refuses_bad_options(tmp_path) -> None:
    for args, message in (
        (["--port", "70000"], "--port must be between 0 and 65535"),
        (["--corpus", str(tmp_path)], "not a VEIL-500 directory"),
        (["--planner-timeout", "0"], "--planner-timeout must be positive"),
    ):
        res = subprocess.run(
            [sys.executable, "-m", "envlex", "serve", *args],
            capture_output=True,
            text=True,
            timeout=300,
            cwd=tmp_path,
        )
        assert res.returncode == 2 and message in res.stderr, res.stderr
