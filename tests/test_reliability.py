"""Hostile but fair use: bad names, files, planners, caches, signals and inputs.

Each test runs ``envlex`` as a user does (a subprocess, or ``envlex.cli.main``) and checks the
exit status and message; none may print a traceback.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from envlex.config import PROJECT_ROOT
from envlex.planning.pddl import decode_action, problem_text
from envlex.world.envfile import environment_from_json
from envlex.world.environment import Literal, atom
from envlex.world.naming import naming

ENV_FILE = PROJECT_ROOT / "data" / "demo" / "env-flat.json"

# A stand-in planner binary: what it does is chosen by its first argument.
FAKE_PLANNER = textwrap.dedent(
    """
    import sys, time
    mode, domain, problem, plan = sys.argv[1:5]
    if mode == "false":
        print("segmentation fault in the search", file=sys.stderr); sys.exit(139)
    if mode == "sleep":
        time.sleep(120)
    if mode == "garbage":
        print("%%% not a plan %%%"); sys.exit(0)
    if mode == "noplan":
        sys.exit(0)
    steps = {"undecodable": "(fly robot)\\n", "wrong": "(moveto sink)\\n", "empty": ""}[mode]
    open(plan, "w").write(steps)
    """
)


def envlex(*args: str, cwd: Path, timeout: float = 300, **kw) -> subprocess.CompletedProcess:  # noqa: ANN003
    env = {**os.environ, **kw.pop("env", {})}
    return subprocess.run(
        [sys.executable, "-m", "envlex", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        **kw,
    )


def no_traceback(res: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in res.stderr, res.stderr[-2000:]


def fake_planner_config(work: Path, mode: str, timeout: float = 20) -> Path:
    script = work / "fake_planner.py"
    script.write_text(FAKE_PLANNER, encoding="utf-8")
    cfg = work / f"{mode}.toml"
    argv = [sys.executable, str(script), mode, "{domain}", "{problem}", "{plan}"]
    cfg.write_text(
        f'[planner]\nname = "command"\ntimeout = {timeout}\ncache_dir = "{work / "plans"}"\n'
        f"[planner.command]\nargv = {json.dumps(argv)}\n",
        encoding="utf-8",
    )
    return cfg


def run_text(work: Path, model: Path, cfg: Path, text: str = "pick up the mug", *extra: str):  # noqa: ANN201
    return envlex(
        "--config", str(cfg), "run", "--env", str(ENV_FILE), "--text", text,
        "--model", str(model), "--json", *extra, cwd=work,
    )  # fmt: skip


@pytest.fixture
def work(tmp_path: Path) -> Path:
    return tmp_path


# --------------------------------------------------------------------------- 1: names


def test_names_that_clash_in_pddl_get_their_own_identifiers() -> None:
    doc = {
        "objects": [
            {"name": "Plate_1", "affordances": ["IsGraspable"], "states": ["Water", "water"]},
            {"name": "plate_1", "affordances": ["IsGraspable"]},
            {"name": "ROBOT", "affordances": ["IsGraspable"]},
            {"name": "onto", "affordances": ["IsPlaceableOn"]},
            {"name": "Thing", "affordances": ["IsPlaceableOn"]},
        ],
        "relations": [["On", "plate_1", "onto"]],
    }
    env = environment_from_json(doc)
    nm = naming(env)
    idents = list(nm.objects.values())
    assert len(set(idents)) == len(idents) and nm.objects["Robot"] == "robot"
    assert nm.objects["ROBOT"] != "robot" and nm.objects["onto"] != "onto"
    assert nm.objects["Thing"] != "thing"  # a type name of the domain
    assert len(set(nm.states.values())) == len(nm.states)
    text = problem_text(env, [Literal(atom("On", "Plate_1", "Thing"))])
    assert "(on plate_1-2 onto-2)" in text or "(on plate_1 onto-2)" in text
    back = decode_action("keep", [nm.objects["Plate_1"], "onto", nm.objects["Thing"]], env)
    assert back.args == ("Plate_1", "On", "Thing")


# --------------------------------------------------------------------------- 2: JSON readers


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("nested", "[" * 100_000 + "]" * 100_000, "nested too deeply"),
        ("digits", '{"objects": [' + "9" * 5000 + "]}", "invalid JSON"),
        ("binary", "\udcff", "not UTF-8"),
    ],
)
def test_broken_json_is_a_located_exit_2(work: Path, name: str, content: str, message: str) -> None:
    f = work / f"{name}.json"
    f.write_bytes(content.encode("utf-8", "surrogateescape"))
    res = envlex("run", "--env", str(f), "--text", "take the mug", cwd=work, timeout=60)
    no_traceback(res)
    assert res.returncode == 2 and message in res.stderr and str(f) in res.stderr


def test_devices_and_fifos_are_refused_not_read(work: Path) -> None:
    fifo = work / "pipe.json"
    os.mkfifo(fifo)
    for path in ("/dev/zero", str(fifo)):
        res = envlex("run", "--env", path, "--text", "take the mug", cwd=work, timeout=60)
        no_traceback(res)
        assert res.returncode == 2 and "not a regular file" in res.stderr


# --------------------------------------------------------------------------- 3, 4: planner


@pytest.mark.parametrize(
    ("mode", "status", "exit_code"),
    [
        ("false", "error", 4),
        ("garbage", "error", 4),
        ("undecodable", "error", 4),
        ("wrong", "refuted", 3),
        ("empty", "refuted", 3),
    ],
)
def test_planner_faults_are_reported_as_what_they_are(
    work: Path, demo_model_file: Path, mode: str, status: str, exit_code: int
) -> None:
    res = run_text(work, demo_model_file, fake_planner_config(work, mode))
    no_traceback(res)
    assert res.returncode == exit_code, res.stderr
    doc = json.loads(res.stdout)
    outcomes = [o for c in doc["clauses"] for o in c["planner_outcomes"]]
    assert outcomes and {o["status"] for o in outcomes} == {status}
    assert doc["actions"] == [] and doc["exit_status"] == exit_code
    if mode == "false":
        assert "segmentation fault" in outcomes[0]["message"]  # the planner's own last lines
    # a refuted plan is not trusted: no "none needed" and nothing kept in the plan cache
    if status == "refuted":
        assert not any(c["grounded"] for c in doc["clauses"])
        assert not list((work / "plans").rglob("*.json"))


def test_text_report_names_the_planner_failure(work: Path, demo_model_file: Path) -> None:
    res = envlex(
        "--config", str(fake_planner_config(work, "false")), "run", "--env", str(ENV_FILE),
        "--text", "pick up the mug", "--model", str(demo_model_file), cwd=work,
    )  # fmt: skip
    assert res.returncode == 4
    assert "planner call 1: error" in res.stdout and "the planner failed" in res.stderr


def test_exit_zero_without_a_plan_is_not_cached_as_unsolvable(
    work: Path, demo_model_file: Path
) -> None:
    res = run_text(work, demo_model_file, fake_planner_config(work, "noplan"))
    no_traceback(res)
    assert res.returncode in (3, 4)
    assert not list((work / "plans").rglob("*.json"))


# --------------------------------------------------------------------------- 6, 8: time


def test_time_limit_ends_a_hanging_planner_with_a_report(work: Path, demo_model_file: Path) -> None:
    start = time.monotonic()
    res = run_text(
        work, demo_model_file, fake_planner_config(work, "sleep"), "pick up the mug",
        "--time-limit", "3",
    )  # fmt: skip
    assert time.monotonic() - start < 60
    no_traceback(res)
    doc = json.loads(res.stdout)
    assert res.returncode == 4 and doc["time_limited"] is True


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_ends_the_planner_and_its_files(
    work: Path, demo_model_file: Path, sig: signal.Signals
) -> None:
    tmp = work / "tmp"
    tmp.mkdir()
    cfg = fake_planner_config(work, "sleep")
    argv = [sys.executable, "-m", "envlex", "--config", str(cfg), "run", "--env", str(ENV_FILE)]
    argv += ["--text", "pick up the mug", "--model", str(demo_model_file)]
    # As a shell's foreground job gets it: SIGINT at its default, also when this test runs in
    # the background (where the shell ignores SIGINT, which a child then inherits).
    proc = subprocess.Popen(
        argv, cwd=work, env={**os.environ, "TMPDIR": str(tmp)},
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while not list(tmp.glob("envlex-plan-*")) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert list(tmp.glob("envlex-plan-*")), "the planner never started"
    time.sleep(0.5)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode in (130, 128 + signal.SIGTERM) and "Traceback" not in err
    time.sleep(0.5)
    assert not list(tmp.glob("envlex-plan-*"))  # its directory removed
    ps = subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout
    assert str(work / "fake_planner.py") not in ps  # and no planner left running


# --------------------------------------------------------------------------- 7: config, caches


@pytest.mark.parametrize("value", ["nan", "inf", "-1", '"soon"'])
def test_bad_planner_timeouts_are_refused(work: Path, value: str) -> None:
    cfg = work / "envlex.toml"
    cfg.write_text(f"[planner]\ntimeout = {value}\n", encoding="utf-8")
    res = envlex("run", "--env", str(ENV_FILE), "--text", "take the mug", cwd=work, timeout=60)
    no_traceback(res)
    assert res.returncode == 2 and "timeout" in res.stderr


@pytest.mark.parametrize(
    "mutate",
    [
        lambda d: d.update(weights="x"),
        lambda d: d.update(weights=d["weights"][:3]),
        lambda d: d["weights"].__setitem__(0, float("nan")),
        lambda d: d.update(stats="x"),
        lambda d: d.update(lexicon={"model": "x"}),
    ],
    ids=["weights-string", "short-weights", "nan-weight", "stats-string", "lexicon-dict"],
)
def test_model_files_of_the_wrong_shape_are_refused(
    work: Path, demo_model_file: Path, mutate
) -> None:  # noqa: ANN001
    doc = json.loads(demo_model_file.read_text())
    mutate(doc)
    bad = work / "bad-model.json"
    bad.write_text(json.dumps(doc).replace("NaN", "NaN"), encoding="utf-8")
    res = envlex("run", "--env", str(ENV_FILE), "--text", "take the mug", "--model", str(bad),
                 cwd=work, timeout=120)  # fmt: skip
    no_traceback(res)
    assert res.returncode == 2 and "model" in res.stderr


# --------------------------------------------------------------------------- 10: --emit-pddl


def test_emit_pddl_writes_only_where_it_may(work: Path, demo_model_file: Path) -> None:
    cfg = work / "envlex.toml"
    cfg.write_text(f'[planner]\ncache_dir = "{work / "plans"}"\n', encoding="utf-8")
    foreign = work / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    outside = work / "outside.txt"
    outside.write_text("keep me")
    link = work / "link"
    link.symlink_to(foreign)
    base = ["--config", str(cfg), "run", "--env", str(ENV_FILE), "--model", str(demo_model_file)]
    for target in (foreign, link, outside):
        res = envlex(*base, "--text", "pick up the mug", "--emit-pddl", str(target), cwd=work)
        no_traceback(res)
        assert res.returncode == 2, (target, res.stderr)
    assert (foreign / "notes.txt").read_text() == "mine" and outside.read_text() == "keep me"
    out = work / "pddl"
    two = "pick up the mug and put it on the snack table"
    assert envlex(*base, "--text", two, "--emit-pddl", str(out), cwd=work).returncode == 0
    assert (out / "clause-02.pddl").is_file()
    (out / "clause-01.plan").unlink()
    (out / "clause-01.plan").symlink_to(outside)  # a link planted where a file goes
    assert (
        envlex(*base, "--text", "pick up the mug", "--emit-pddl", str(out), cwd=work).returncode
        == 0
    )
    assert outside.read_text() == "keep me" and not (out / "clause-02.pddl").exists()


# --------------------------------------------------------------------------- 11: validation


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"objects": ["Plate_1\n"]}, "not a valid name"),
        ({"objects": ["Plate_1"], "relations": [["On", "Plate_1", "Plate_1"]]}, "itself"),
        ({"objects": ["Counter_1"], "relations": [["On", "Robot", "Counter_1"]]}, "robot"),
        ({"objects": ["Cup_1", "Mug_1"], "relations": [["Grasping", "Cup_1", "Mug_1"]]}, "robot"),
    ],
)
def test_impossible_environments_are_refused(work: Path, doc: dict, message: str) -> None:
    f = work / "env.json"
    f.write_text(json.dumps(doc), encoding="utf-8")
    res = envlex("pddl", "--env", str(f), "--goal", "(Near Robot Robot)", "-o", str(work / "o"),
                 cwd=work, timeout=60)  # fmt: skip
    no_traceback(res)
    assert res.returncode == 2 and message in res.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["pddl", "--env", str(ENV_FILE), "--goal", "(Flies Plate_1 Sink)"], "no predicate"),
        (["pddl", "--env", str(ENV_FILE), "--goal", ""], "empty"),
        (["run", "--env", str(ENV_FILE), "--text", "take it", "--planner", ""], "empty"),
    ],
)
def test_bad_options_are_refused(work: Path, args: list[str], message: str) -> None:
    res = envlex(*args, cwd=work, timeout=60)
    no_traceback(res)
    assert res.returncode == 2 and message in res.stderr


def test_json_for_a_text_without_clauses_and_escaped_text(
    work: Path, demo_model_file: Path
) -> None:
    cfg = work / "envlex.toml"
    cfg.write_text(f'[planner]\ncache_dir = "{work / "plans"}"\n', encoding="utf-8")
    base = ["--config", str(cfg), "run", "--env", str(ENV_FILE), "--model", str(demo_model_file)]
    res = envlex(*base, "--text", "hello there", "--json", cwd=work)
    assert res.returncode == 3 and json.loads(res.stdout)["clauses"] == []
    res = envlex(*base, "--text", "hello \x1b[31mthere\u202e", cwd=work)
    assert "\x1b" not in res.stdout + res.stderr and "\\x1b" in res.stderr
    assert "\u202e" not in res.stdout + res.stderr


def test_pool_workers_take_the_default_sigterm() -> None:
    """A forked worker must not keep the CLI's SIGTERM → SystemExit handler: the pool's
    terminate() would raise it inside the queue lock and hang the other workers."""
    import multiprocessing as mp
    import signal

    from envlex.workers import pool_worker_init

    def exit_on_term(signum: int, frame: object) -> None:
        raise SystemExit(143)

    old = signal.signal(signal.SIGTERM, exit_on_term)
    try:
        with mp.get_context("fork").Pool(1, initializer=pool_worker_init) as pool:
            handlers = pool.apply(_worker_handlers)
    finally:
        signal.signal(signal.SIGTERM, old)
    assert handlers == (int(signal.SIG_DFL), int(signal.SIG_IGN))


def _worker_handlers() -> tuple[int, int]:
    import signal

    return int(signal.getsignal(signal.SIGTERM)), int(signal.getsignal(signal.SIGINT))
