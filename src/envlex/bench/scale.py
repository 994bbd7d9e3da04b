"""The ``scale`` benchmark: ``envlex run`` on households ten times as large, phase by phase.

Two synthetic homes are made from the demo household (``data/demo/env-home.json``):

* *×10*: the household's objects replicated with new names until there are ten times as many
  (``Mug_1`` → ``Mug_101``, ``Mug_201``, …; a television's buttons follow their set,
  ``Tv_101PowerButton``), with their relations (``On Mug_101 Counter_101``) and states.
  Objects without a number and the stove's knobs and burners (wired to the one stove by
  name) are not copied;
* *+1,000*: the household with 1,000 extra graspable boxes on the counter.

Each home runs the same instructions with ``envlex run --env FILE --text ... --model FILE
--json`` as a subprocess, on a fresh plan cache and then again with it warm; the report's
own timings give the phases (loading the environment, the model, parsing, choosing the
postconditions, planning), the rest of the wall time is start-up. Figures are printed for
the original and each large home, with their ratios.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from envlex.bench import BenchContext, benchmark, cache_config
from envlex.world.environment import Atom, Environment, ObjectInfo

TEXTS = (
    "pick up the mug and put it on the coffee table",
    "fill the kettle with water and put it on the stove",
    "turn on the tv",
)

_NUMBERED = re.compile(r"^(.*?_)(\d+)(.*)$")
_NOT_COPIED = ("StoveKnob_", "StoveFire_")


def _renamed(name: str, k: int) -> str | None:
    """Copy ``k``'s name for ``name`` (``Mug_1`` → ``Mug_{100k+1}``), ``None`` if not copied."""
    m = _NUMBERED.match(name)
    if m is None or name.startswith(_NOT_COPIED):
        return None
    return f"{m.group(1)}{100 * k + int(m.group(2))}{m.group(3)}"


def replicated(env: Environment, factor: int = 10) -> Environment:
    """``env`` with its numbered objects copied until it has ``factor`` times the objects."""
    copyable = [o for o in env.objects if _renamed(o.name, 1) is not None]
    if not copyable:
        return env
    copies = math.ceil((factor - 1) * len(env.objects) / len(copyable))
    objects = list(env.objects)
    atoms = list(env.atoms)
    for k in range(1, copies + 1):
        names = {o.name: _renamed(o.name, k) for o in env.objects}
        for o in copyable:
            objects.append(ObjectInfo(str(names[o.name]), o.affordances))
        for a in env.atoms:
            args = tuple(names.get(x) or x for x in a.args)
            if args != a.args:
                atoms.append(Atom(a.pred, args))
    return Environment.make(objects, atoms)


def with_boxes(env: Environment, n: int = 1000, on: str = "Counter_1") -> Environment:
    """``env`` with ``n`` graspable boxes standing on ``on``."""
    boxes = [ObjectInfo(f"Box_{i}", frozenset({"IsGraspable"})) for i in range(1, n + 1)]
    atoms = [*env.atoms, *(Atom("On", (b.name, on)) for b in boxes)]
    return Environment.make([*env.objects, *boxes], atoms)


@benchmark(
    "scale",
    help="envlex run on the demo home, on it replicated ten times and with 1,000 extra boxes: "
    "seconds per phase and the ratios (goal: at most 10x for 10x the objects)",
    factor="10",
    boxes="1000",
)
def bench_scale(ctx: BenchContext) -> None:
    """``envlex run`` on the original, the ×10 and the +1,000-box homes, cold and warm."""
    from envlex.config import PROJECT_ROOT
    from envlex.model.store import save_model
    from envlex.pipeline.models import corpus_model
    from envlex.world.envfile import read_environment_file, write_environment_file
    from envlex.world.veil import load_corpus

    home = read_environment_file(PROJECT_ROOT / "data" / "demo" / "env-home.json")
    homes = {
        "original": home,
        f"x{ctx.option('factor')}": replicated(home, int(ctx.option("factor"))),
        f"+{ctx.option('boxes')} boxes": with_boxes(home, int(ctx.option("boxes"))),
    }
    stored = corpus_model(load_corpus(), ctx.config, progress=not ctx.quiet)
    summary: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="envlex-bench-scale-") as tmp:
        model = save_model(
            stored.model, stored.grounder, Path(tmp, "model.json"), stored.trained_on
        )
        for label, env in homes.items():
            path = Path(tmp, f"env-{len(summary)}.json")
            write_environment_file(env, path)
            plans = Path(tmp, f"plans-{len(summary)}")
            cfg = cache_config(Path(tmp, f"cfg-{len(summary)}.toml"), plans)
            runs = {
                kind: [_run(path, text, model, cfg) for text in TEXTS]
                for kind in ("cold", "warm")
            }
            summary[label] = {
                "objects": len(env.objects),
                "atoms": len(env.atoms),
                **{kind: _phases(r) for kind, r in runs.items()},
            }
    base = summary["original"]
    for label, fig in summary.items():
        for kind in ("cold", "warm"):
            parts = "  ".join(f"{k}={v:.3f}" for k, v in fig[kind].items())
            ratio = ""
            if label != "original":
                r = fig[kind]["wall_s"] / max(base[kind]["wall_s"], 1e-9)
                ratio = f"  (wall x{r:.2f} for x{fig['objects'] / base['objects']:.1f} objects)"
            print(
                f"{ctx.name}: {label} ({fig['objects']} objects, {fig['atoms']} atoms), {kind}, "
                f"seconds per text: {parts}{ratio}",
                flush=True,
            )
    ctx.note("homes", summary)


def _run(env: Path, text: str, model: Path, cfg: Path) -> dict[str, float]:
    argv = [sys.executable, "-m", "envlex", "--config", str(cfg), "run", "--env", str(env)]
    argv += ["--text", text, "--model", str(model), "--json", "--parser", "envlex"]
    start = time.perf_counter()
    before = os.times()
    res = subprocess.run(argv, capture_output=True, text=True, env=dict(os.environ))
    after = os.times()
    wall = time.perf_counter() - start
    if res.returncode not in (0, 3):
        raise RuntimeError(f"envlex run failed on {env}: {res.stderr[-300:]}")
    report = json.loads(res.stdout) if res.stdout.strip() else {}
    t = report.get("timings", {})
    planning = float(report.get("planner_stats", {}).get("planner_s", 0.0))
    total = float(t.get("total_s", wall))
    return {
        "wall_s": wall,
        "cpu_s": (after.children_user - before.children_user)
        + (after.children_system - before.children_system),
        "start_up_s": max(0.0, wall - total),
        "load_env_s": float(t.get("load_env_s", 0.0)),
        "model_s": float(t.get("model_s", 0.0)),
        "parse_s": float(t.get("parse_s", 0.0)),
        "choose_s": max(0.0, float(t.get("infer_s", 0.0)) - planning),
        "plan_s": planning,
    }


def _phases(runs: list[dict[str, float]]) -> dict[str, float]:
    """Mean seconds per text of each phase."""
    return {k: round(math.fsum(r[k] for r in runs) / len(runs), 4) for k in runs[0]}
