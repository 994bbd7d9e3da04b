"""``envlex run``: carry out one instruction in an environment and show what happened.

It prints the clauses parsed, for each the chosen postcondition and where it came from (a
lexicon entry learned from a training clause, or the test-time search), the plan, and the
net change to the environment; ``--json`` gives the same as one object with timings, and
``--emit-pddl DIR`` writes the domain and each clause's planning problem.

The work is done by :func:`execute` on injected parts (a system with ``predict``, a
simulator, the PDDL compiler), so it can be tested with fakes; :func:`run` wires the real
ones from the command line.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from envlex.config import load_config
from envlex.errors import InputError
from envlex.evaluation.system import ClauseTrace, TextInput
from envlex.language.clause import Clause
from envlex.world.action import Action
from envlex.world.environment import Atom, Environment

NAME = "run"

EXIT_OK = 0
EXIT_NONE_GROUNDED = 3

_ORIGIN_RE = re.compile(r"\b(train|test) (\S+?)#(\d+)\b")


# --------------------------------------------------------------------------- report


@dataclass(frozen=True)
class ClauseReport:
    """One clause: what was parsed and what the model did with it."""

    index: int
    clause: Clause
    trace: ClauseTrace
    origin_text: str = ""
    problem_file: str = ""

    @property
    def grounded(self) -> bool:
        return bool(self.trace.postcondition)


@dataclass(frozen=True)
class RunReport:
    """Everything ``envlex run`` shows for one text."""

    text: str
    env_source: str
    initial: Environment
    final: Environment
    clauses: tuple[ClauseReport, ...]
    actions: tuple[Action, ...]
    inapplicable: int
    parser: str = "envlex"
    model: str = ""
    planner: str = ""
    timings: dict[str, float] = field(default_factory=dict)
    planner_stats: dict[str, Any] = field(default_factory=dict)
    pddl_dir: str = ""

    @property
    def grounded(self) -> int:
        return sum(c.grounded for c in self.clauses)

    @property
    def added(self) -> list[Atom]:
        return sorted(self.initial.diff(self.final)[0])

    @property
    def removed(self) -> list[Atom]:
        return sorted(self.initial.diff(self.final)[1])

    @property
    def exit_status(self) -> int:
        return EXIT_OK if self.grounded else EXIT_NONE_GROUNDED


Lookup = Callable[[str, str, int], "str | None"]


def describe_origin(trace: ClauseTrace, lookup: Lookup | None) -> str:
    """Where the chosen postcondition came from, in words."""
    if not trace.postcondition:
        return ""
    verb = trace.origin.split(" ")[0] if trace.origin else ""
    m = _ORIGIN_RE.search(trace.origin or "")
    if trace.source == "search":
        return "test-time search (environment-driven; no lexicon entry of this verb was chosen)"
    if trace.source != "lexicon":
        return f"{trace.source or 'unknown source'} {trace.origin}".strip()
    if not m:
        return f"lexicon entry of verb {verb!r}"
    kind, ex_id, clause_no = m.group(1), m.group(2), int(m.group(3))
    said = lookup(kind, ex_id, clause_no) if lookup else None
    quoted = f' "{said}"' if said else ""
    if kind == "train":
        return (
            f"lexicon entry of verb {verb!r} learned from training example {ex_id}, "
            f"clause {clause_no + 1}{quoted}"
        )
    return (
        f"lexicon entry of verb {verb!r} found by the search on text {ex_id}, "
        f"clause {clause_no + 1}{quoted}"
    )


def _clause_json(c: ClauseReport) -> dict[str, Any]:
    cl, tr = c.clause, c.trace
    descs = [
        {
            "text": d.text,
            "head": d.head,
            "modifiers": list(d.modifiers),
            **({"relative": d.relative} if d.relative else {}),
            "anaphor": d.anaphor,
        }
        for d in cl.descriptions
    ]
    rels = [
        {
            "left": cl.descriptions[r.left].text if r.left < len(cl.descriptions) else r.left,
            "word": r.word,
            "right": cl.descriptions[r.right].text if r.right < len(cl.descriptions) else r.right,
        }
        for r in cl.relations
    ]
    cond = getattr(cl, "condition", None)
    extra = {k: v for k, v in tr.extra.items() if k != "contributions"}
    return {
        "index": c.index + 1,
        "sentence": cl.sentence,
        "verb": cl.verb,
        "particles": list(getattr(cl, "particles", ()) or ()),
        "descriptions": descs,
        "relations": rels,
        "condition": _condition_json(cond),
        "duration_minutes": getattr(cl, "duration", None),
        "grounded": c.grounded,
        "postcondition": tr.postcondition or None,
        "source": tr.source or None,
        "origin": tr.origin or None,
        "origin_text": c.origin_text or None,
        "explored": tr.explored,
        "planner_calls": tr.planner_calls,
        "plan": list(tr.plan),
        "problem_file": c.problem_file or None,
        "score_contributions": tr.extra.get("contributions"),
        "details": extra,
    }


def _condition_json(cond: Any) -> dict[str, Any] | None:
    if cond is None:
        return None
    out = {"kind": getattr(cond, "kind", ""), "text": getattr(cond, "text", "")}
    post = getattr(cond, "postcondition", None)
    if callable(post):
        out["formula"] = post()
    return out


def report_json(rep: RunReport) -> dict[str, Any]:
    """The report as one JSON-ready object."""
    return {
        "text": rep.text,
        "environment": {
            "source": rep.env_source,
            "objects": len(rep.initial.objects),
            "atoms": len(rep.initial.atoms),
        },
        "parser": rep.parser,
        "model": rep.model,
        "planner": rep.planner,
        "clauses": [_clause_json(c) for c in rep.clauses],
        "grounded": rep.grounded,
        "actions": [str(a) for a in rep.actions],
        "inapplicable": rep.inapplicable,
        "net_change": {
            "added": [str(a) for a in rep.added],
            "removed": [str(a) for a in rep.removed],
        },
        "pddl_dir": rep.pddl_dir or None,
        "planner_stats": rep.planner_stats,
        "timings": {k: round(v, 4) for k, v in rep.timings.items()},
        "exit_status": rep.exit_status,
    }


def _desc_line(cl: Clause) -> str:
    parts = []
    for d in cl.descriptions:
        extra = " (anaphor)" if d.anaphor else ""
        if d.relative:
            extra += f" [that {d.relative}]"
        parts.append(f"{d.text}{extra}")
    return "; ".join(parts) or "(none)"


def _rel_line(cl: Clause) -> str:
    def name(i: int) -> str:
        return cl.descriptions[i].text if 0 <= i < len(cl.descriptions) else f"#{i}"

    return "; ".join(f"{name(r.left)} -{r.word}-> {name(r.right)}" for r in cl.relations)


def format_report(rep: RunReport, verbose: bool = False) -> str:
    """The report as text for people."""
    lines = [
        f'text: "{rep.text}"',
        f"environment: {rep.env_source} ({len(rep.initial.objects)} objects, "
        f"{len(rep.initial.atoms)} true atoms)",
    ]
    if rep.model:
        lines.append(f"model: {rep.model}")
    lines.append(f"parser: {rep.parser}; planner: {rep.planner}")
    lines.append(f"clauses parsed: {len(rep.clauses)}")
    for c in rep.clauses:
        cl, tr = c.clause, c.trace
        verb = " ".join([cl.verb, *getattr(cl, "particles", ())])
        lines.append("")
        lines.append(
            f"clause {c.index + 1}: {verb}({', '.join(d.text for d in cl.descriptions)})"
            + (f'   "{cl.sentence.strip()}"' if cl.sentence.strip() else "")
        )
        lines.append(f"  descriptions: {_desc_line(cl)}")
        if cl.relations:
            lines.append(f"  relations:    {_rel_line(cl)}")
        cond = _condition_json(getattr(cl, "condition", None))
        if cond:
            lines.append(
                f"  condition:    {cond['kind']} {cond['text']}"
                + (f"  ~ {cond['formula']}" if cond.get("formula") else "")
            )
        if getattr(cl, "duration", None):
            lines.append(f"  duration:     {cl.duration:g} minutes")
        if c.grounded:
            lines.append(f"  postcondition: {tr.postcondition}")
            lines.append(f"  from: {c.origin_text}")
            if verbose and tr.extra.get("entry"):
                lines.append(f"  entry: {tr.extra['entry']}  mapping: {tr.extra.get('mapping')}")
        else:
            lines.append("  postcondition: none satisfiable: no actions for this clause")
        lines.append(
            f"  considered: {tr.explored} logical forms, {tr.planner_calls} planner call(s)"
        )
        if tr.plan:
            lines.append(f"  plan ({len(tr.plan)} actions): " + "; ".join(tr.plan))
        elif c.grounded:
            lines.append("  plan: none needed (the postcondition already holds)")
        if c.problem_file:
            lines.append(f"  PDDL problem: {c.problem_file}")
    lines.append("")
    added, removed = rep.added, rep.removed
    lines.append(f"net change ({len(added)} added, {len(removed)} removed):")
    lines += [f"  + {a}" for a in added] + [f"  - {a}" for a in removed]
    if not added and not removed:
        lines.append("  (none)")
    total = rep.timings.get("total_s")
    lines.append(
        f"result: {rep.grounded} of {len(rep.clauses)} clause(s) grounded, {len(rep.actions)} "
        f"action(s), {rep.inapplicable} inapplicable" + (f"; {total:.2f} s" if total else "")
    )
    if rep.pddl_dir:
        lines.append(f"PDDL written to {rep.pddl_dir}")
    if verbose and rep.planner_stats:
        lines.append("planner: " + ", ".join(f"{k} {v}" for k, v in rep.planner_stats.items()))
    return "\n".join(lines)


# --------------------------------------------------------------------------- execution


def _simulate(simulator: Any, env: Environment, plan: Sequence[str]) -> tuple[Environment, int]:
    acts = [Action.parse(a) for a in plan]
    if not acts:
        return env, 0
    res = simulator.run(env, acts)
    bad = res.inapplicable if isinstance(res.inapplicable, int) else len(res.inapplicable)
    return res.env, bad


def write_pddl(
    out_dir: Path,
    initial: Environment,
    clauses: Sequence[Clause],
    traces: Sequence[ClauseTrace],
    simulator: Any,
    domain_text: Callable[[], str],
    problem_text: Callable[..., str],
) -> dict[int, str]:
    """Write ``domain.pddl`` and ``clause-NN.pddl`` (+ ``.plan``) per grounded clause.

    Each problem starts from the environment the clause's plan ran in (the earlier plans
    simulated), so the files are exactly what a planner had to solve.
    """
    from envlex.semantics.logical_form import parse_postcondition

    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "domain.pddl").write_text(domain_text(), encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{out_dir}: cannot write PDDL files: {exc.strerror}") from None
    written: dict[int, str] = {}
    env = initial
    for i, tr in enumerate(traces):
        if tr.postcondition:
            goal = sorted(parse_postcondition(tr.postcondition))
            name = f"clause-{i + 1:02d}"
            text = problem_text(env, goal, name=f"envlex-{name}")
            head = (
                f"; envlex run, clause {i + 1}: {clauses[i]}\n"
                f"; goal (postcondition): {tr.postcondition}\n"
            )
            (out_dir / f"{name}.pddl").write_text(head + text, encoding="utf-8")
            plan = "".join(f"({a.lower()})\n" for a in tr.plan) or "; empty plan\n"
            (out_dir / f"{name}.plan").write_text(plan, encoding="utf-8")
            written[i] = str(out_dir / f"{name}.pddl")
        env, _ = _simulate(simulator, env, tr.plan)
    return written


def execute(
    text: str,
    env: Environment,
    clauses: Sequence[Clause],
    system: Any,
    simulator: Any,
    *,
    env_source: str = "",
    parser: str = "envlex",
    model: str = "",
    planner: str = "",
    origin_lookup: Callable[[str, str, int], str | None] | None = None,
    emit_dir: Path | None = None,
    domain_text: Callable[[], str] | None = None,
    problem_text: Callable[..., str] | None = None,
    timings: dict[str, float] | None = None,
    planner_stats: Callable[[], dict[str, Any]] | None = None,
    text_id: str = "run",
) -> RunReport:
    """Carry out ``clauses`` with ``system.predict`` and build the report."""
    timings = dict(timings or {})
    start = time.perf_counter()
    pred = system.predict(TextInput(text_id, text, tuple(clauses), env))
    timings["infer_s"] = time.perf_counter() - start
    traces = list(pred.trace)
    if len(traces) != len(clauses):  # a system may trace fewer clauses: pad for display
        traces += [ClauseTrace(str(c)) for c in clauses[len(traces) :]]
    final, bad = _simulate(simulator, env, [str(a) for a in pred.actions])
    files: dict[int, str] = {}
    if emit_dir is not None:
        if domain_text is None or problem_text is None:
            from envlex.planning import pddl

            domain_text, problem_text = pddl.domain_text, pddl.problem_text
        t0 = time.perf_counter()
        files = write_pddl(emit_dir, env, clauses, traces, simulator, domain_text, problem_text)
        timings["emit_pddl_s"] = time.perf_counter() - t0
    reports = tuple(
        ClauseReport(i, c, tr, describe_origin(tr, origin_lookup), files.get(i, ""))
        for i, (c, tr) in enumerate(zip(clauses, traces, strict=False))
    )
    return RunReport(
        text,
        env_source,
        env,
        final,
        reports,
        tuple(pred.actions),
        bad,
        parser,
        model,
        planner,
        timings,
        planner_stats() if planner_stats else {},
        str(emit_dir) if emit_dir else "",
    )


# --------------------------------------------------------------------------- wiring


class LoggingPlanner:
    """A planner wrapper that reports every call on stderr (``--verbose``)."""

    def __init__(self, inner: Any, stream: TextIO = sys.stderr) -> None:
        self.inner = inner
        self.name = inner.name
        self.identity = getattr(inner, "identity", inner.name)
        self.stream = stream
        self.calls = 0

    def solve(self, domain: str, problem: str, timeout: float | None = None) -> Any:
        self.calls += 1
        res = self.inner.solve(domain, problem, timeout)
        goal = re.search(r"\(:goal\s*(.*?)\)\s*\)\s*$", problem, re.S)
        shown = " ".join(goal.group(1).split())[:100] if goal else ""
        where = "cache hit" if getattr(res, "cached", False) else "planned"
        print(
            f"envlex: planner call {self.calls}: {res.status.value} in {res.seconds:.2f} s "
            f"({where}, {len(res.steps)} steps) goal {shown}",
            file=self.stream,
        )
        return res

    def stats(self) -> dict[str, Any]:
        inner = getattr(self.inner, "stats", None)
        return inner() if callable(inner) else {"calls": self.calls}


def model_system(stored: Any, planner: Any, simulator: Any, config: dict[str, Any]) -> Any:
    """The full model (lexicon + search) as a system; it works on a copy of the lexicon, so a
    run never changes the loaded model."""
    from envlex.model.systems import make_model_system

    return make_model_system(
        "full", stored.model, planner, simulator, stored.grounder, config.get("model") or None
    )


def parse_text(text: str, env: Environment) -> list[Clause]:
    """envlex's own parser: text to the clause sequence in ``env``."""
    try:
        from envlex.language.parse import parse
    except ImportError:
        raise InputError(
            "envlex's parser (envlex.language.parse) is not available in this build; "
            "use --parser corpus with --example N"
        ) from None
    return list(parse(text, env))


def origin_lookup_for(
    trained_on: dict[str, Any], corpus_dir: str | None = None
) -> Callable[[str, str, int], str | None]:
    """A function naming the training clause an entry came from (its sentence)."""
    cache: dict[str, Any] = {}

    def data() -> Any:
        if "corpus" not in cache:
            try:
                if trained_on.get("corpus") == "demo":
                    from envlex.demo import demo_corpus

                    cache["corpus"] = demo_corpus()
                else:
                    from envlex.world.veil import find_corpus, load_corpus

                    root = find_corpus(corpus_dir)
                    cache["corpus"] = load_corpus(root) if root else None
            except Exception:  # noqa: BLE001 -- naming the origin is a courtesy, never fatal
                cache["corpus"] = None
        return cache["corpus"]

    def lookup(kind: str, ex_id: str, clause_no: int) -> str | None:
        if kind != "train" or not ex_id.isdigit() or data() is None:
            return None
        try:
            ex = data()[int(ex_id)]
            sent = ex.clauses[clause_no].clause.sentence or ex.text
        except (InputError, IndexError, KeyError):
            return None
        return " ".join(sent.replace(" ,", ",").split()).strip(" .,") or None

    return lookup


def _progress_note(quiet: bool) -> Callable[[str], None]:
    def note(msg: str) -> None:
        if not quiet:
            print(f"envlex: {msg}", file=sys.stderr)

    return note


def resolve_input(args: argparse.Namespace) -> tuple[Environment, str, str, list[Clause] | None]:
    """``(environment, its source, text, corpus clauses or None)`` from the options."""
    from envlex.world.envfile import load_environment

    if args.example is not None and args.env:
        raise InputError("give either --env FILE or --example N, not both")
    corpus_clauses = None
    if args.example is not None:
        from envlex.world.veil import load_corpus

        corpus = load_corpus(args.corpus)
        ex = corpus[args.example]
        env, source = ex.demo.initial, f"VEIL-500 example {args.example} (start environment)"
        text = ex.text if args.text is None else args.text
        if args.text is None:
            corpus_clauses = [c.clause for c in ex.clauses]
    elif args.env:
        env, source = load_environment(args.env, args.corpus), args.env
        text = args.text
    else:
        raise InputError("no environment: give --env FILE (JSON or .instenv) or --example N")
    if text is None:
        raise InputError('no instruction: give --text "..." (or --example N for its own text)')
    if not text.strip():
        raise InputError('the instruction text is empty: give --text "put the mug on the table"')
    if args.parser == "corpus" and corpus_clauses is None:
        raise InputError(
            "--parser corpus needs --example N without --text "
            "(it uses the corpus parse of that text)"
        )
    return env, source, text, corpus_clauses


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        NAME,
        help="carry out an instruction in an environment and show what happened",
        description="Parse an instruction into clauses, choose a postcondition for each with "
        "the trained model (lexicon entry or test-time search), plan it, simulate the plan, and "
        "print the clauses, postconditions with their origin, plans and the net change. "
        "Exit status: 0 success, 2 bad input, 3 no clause could be grounded.",
        epilog="examples:\n"
        "  envlex run --env data/demo/env-flat.json --text 'switch on the tv'\n"
        "  envlex run --example 12 --json\n"
        "  envlex run --example 12 --parser corpus --emit-pddl problems/",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--env",
        metavar="FILE",
        help="environment: a JSON environment file, a VEIL-500 .instenv (first step), or example:N",
    )
    p.add_argument(
        "--example",
        type=int,
        metavar="N",
        help="a VEIL-500 example: its start environment (and its text unless --text)",
    )
    p.add_argument("--text", metavar="TEXT", help="the instruction")
    p.add_argument(
        "--parser",
        choices=("envlex", "corpus"),
        default="envlex",
        help="envlex's parser (default) or the corpus parse of --example N",
    )
    p.add_argument(
        "--model",
        metavar="FILE",
        help="trained model file (envlex train -o FILE); default: train on VEIL-500 "
        "training texts if found, else on the demo set (cached after the first run)",
    )
    p.add_argument(
        "--planner",
        metavar="NAME",
        help="planner: fast-downward, symk, enhsp or command (default from envlex.toml)",
    )
    p.add_argument("--corpus", metavar="DIR", help="VEIL-500 directory (default: looked up)")
    p.add_argument(
        "--emit-pddl",
        metavar="DIR",
        help="write domain.pddl and clause-NN.pddl (+ .plan) for each solved clause",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object (with timings)")
    out = p.add_mutually_exclusive_group()
    out.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="print only the actions, one per line; no progress or notes",
    )
    out.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="also report each planner call (with cache hits) and the chosen entries",
    )
    p.set_defaults(func=run)


def _make_planner(name: str | None, config: dict[str, Any]) -> Any:
    from envlex.planning.planners import make_planner

    return make_planner(name, config)


def run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    config = load_config(getattr(args, "config", None))
    note = _progress_note(args.quiet or args.json)
    env, source, text, corpus_clauses = resolve_input(args)
    timings["load_env_s"] = time.perf_counter() - t0

    if args.model:  # a model file of another version fails before anything slow runs
        from envlex.model.store import read_document

        read_document(args.model)
    planner = _make_planner(args.planner, config)  # fail fast on a bad planner name
    if args.verbose:
        planner = LoggingPlanner(planner)
    from envlex.world.simulator import default_simulator

    simulator = default_simulator()

    t = time.perf_counter()
    stored, how, _ = _obtain_model(args, config, simulator, note)
    timings["model_s"] = time.perf_counter() - t

    t = time.perf_counter()
    clauses = corpus_clauses if args.parser == "corpus" else parse_text(text, env)
    timings["parse_s"] = time.perf_counter() - t

    if not clauses:
        print(
            f'envlex run: no clause found in the text "{text}": nothing to ground', file=sys.stderr
        )
        return EXIT_NONE_GROUNDED
    system = model_system(stored, planner, simulator, config)
    rep = execute(
        text,
        env,
        clauses,
        system,
        simulator,
        env_source=source,
        parser=args.parser,
        model=f"{stored.description}, {how}",
        planner=planner.name,
        origin_lookup=origin_lookup_for(stored.trained_on, args.corpus),
        emit_dir=Path(args.emit_pddl) if args.emit_pddl else None,
        timings=timings,
        planner_stats=lambda: _planner_stats(planner),
    )
    rep.timings["total_s"] = time.perf_counter() - t0
    emit(rep, args, sys.stdout)
    if rep.exit_status == EXIT_NONE_GROUNDED and not args.json:
        print(
            "envlex run: no clause could be grounded (no satisfiable postcondition)",
            file=sys.stderr,
        )
    return rep.exit_status


def _planner_stats(planner: Any) -> dict[str, Any]:
    """The planner's call/hit counters and the in-process plan memo's."""
    from envlex.planning.solve import memo_stats

    stats = getattr(planner, "stats", None)
    out = dict(stats()) if callable(stats) else {}
    out["memo"] = memo_stats()
    return out


def _obtain_model(
    args: argparse.Namespace, config: dict[str, Any], simulator: Any, note: Callable[[str], None]
) -> tuple[Any, str, float]:
    from envlex.cli.train_cmd import obtain_model

    return obtain_model(
        args.model,
        config,
        corpus_dir=args.corpus,
        quiet=args.quiet or args.json,
        simulator=simulator,
        log=note,
    )


def emit(rep: RunReport, args: argparse.Namespace, out: TextIO) -> None:
    """Print the report as ``--json``, ``--quiet`` or text asks."""
    if args.json:
        print(json.dumps(report_json(rep), indent=1), file=out)
    elif args.quiet:
        for a in rep.actions:
            print(a, file=out)
    else:
        print(format_report(rep, args.verbose), file=out)


# --------------------------------------------------------------------------- demo


def demo_pipeline(
    out: TextIO,
    planner: str | None = None,
    config: dict[str, Any] | None = None,
    quiet: bool = False,
    as_json: bool = False,
    stored: Any = None,
    only: Sequence[int] | None = None,
) -> int:
    """The bundled demo: train on ``data/demo`` (fresh), then run each demo instruction.

    ``stored`` skips training (a model trained on the demo set already); ``only`` runs the
    instructions with these 1-based numbers (both for tests).
    """
    from envlex.cli.train_cmd import train_stored
    from envlex.demo import demo_corpus, demo_instructions, demo_verbs
    from envlex.semantics.lexicon import verb_key
    from envlex.world.envfile import read_environment_file
    from envlex.world.simulator import default_simulator

    config = config or load_config()
    t0 = time.perf_counter()
    simulator = default_simulator()
    plan = _make_planner(planner, config)
    corpus = demo_corpus(simulator=simulator)
    trained_on = {"corpus": "demo", "texts": len(corpus.train_ids)}
    if stored is None:
        stored, _ = train_stored(
            corpus, trained_on, config, cache=False, quiet=quiet, simulator=simulator
        )
    verbs = demo_verbs(corpus.items)
    meta = getattr(stored.model, "meta", {}) or {}
    train_s = time.perf_counter() - t0
    docs: list[dict[str, Any]] = []
    if not as_json:
        print(
            f"== envlex demo: trained on {len(corpus.items)} demonstrated instructions "
            f"({sum(len(e.clauses) for e in corpus.items)} clauses, "
            f"{sum(len(e.demo.actions) for e in corpus.items)} actions) in {train_s:.1f} s",
            file=out,
        )
        print(f"   verbs learned ({len(verbs)}): {', '.join(verbs)}", file=out)
        print(
            f"   lexicon: {len(stored.model.lexicon)} entries; CRF weights fit on "
            f"{meta.get('tune_texts', '?')} held-out texts",
            file=out,
        )
    lookup = origin_lookup_for(trained_on)
    grounded_all = 0
    instructions = demo_instructions()
    # One system for all instructions, in order: entries the search finds for a new verb
    # join its lexicon, so a later instruction can reuse them (as in the paper's test runs).
    system = model_system(stored, plan, simulator, config)
    for k, ins in enumerate(instructions):
        if only is not None and k + 1 not in only:
            continue
        env = read_environment_file(ins.env_file)
        t = time.perf_counter()
        clauses = parse_text(ins.text, env)
        timings = {"parse_s": time.perf_counter() - t}
        rep = execute(
            ins.text,
            env,
            clauses,
            system,
            simulator,
            env_source=_shown_path(ins.env_file),
            model="demo training set",
            planner=plan.name,
            origin_lookup=lookup,
            timings=timings,
            text_id=f"demo-{k + 1}",
        )
        rep.timings["total_s"] = time.perf_counter() - t
        grounded_all += bool(clauses) and rep.grounded == len(rep.clauses)
        unseen = sorted({verb_key(c.clause.verb) for c in rep.clauses} - set(verbs))
        if as_json:
            doc = report_json(rep)
            doc["note"] = ins.note
            doc["unseen_verbs"] = unseen
            docs.append(doc)
        else:
            print(f"\n== instruction {k + 1}: {ins.note}", file=out)
            if unseen:
                print(f"   (verb never seen in training: {', '.join(unseen)})", file=out)
            print(format_report(rep), file=out)
    total = time.perf_counter() - t0
    if as_json:
        print(
            json.dumps(
                {
                    "train": {
                        "texts": len(corpus.items),
                        "verbs": verbs,
                        "lexicon_entries": len(stored.model.lexicon),
                        "seconds": round(train_s, 3),
                    },
                    "instructions": docs,
                    "fully_grounded": grounded_all,
                    "seconds": round(total, 3),
                },
                indent=1,
            ),
            file=out,
        )
    else:
        ran = len(instructions) if only is None else len(set(only))
        print(
            f"\n== demo done: {grounded_all} of {ran} instructions had every "
            f"clause grounded; {total:.1f} s",
            file=out,
        )
    return 0


def _shown_path(path: Path) -> str:
    """A path relative to the project (or the working directory) when it is inside it."""
    from envlex.config import PROJECT_ROOT

    for base in (Path.cwd(), PROJECT_ROOT):
        try:
            return str(path.resolve().relative_to(base.resolve()))
        except ValueError:
            continue
    return str(path)
