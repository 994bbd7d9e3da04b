"""``envlex eval``: Table 3 on VEIL-500 — every system beside the paper's figures."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from envlex.cli.demo_cmd import print_demo
from envlex.config import load_config
from envlex.errors import InputError
from envlex.evaluation.rows import BY_NAME, ROW_KEYS
from envlex.pipeline.evaluate import evaluate
from envlex.workers import default_jobs
from envlex.world.veil import find_corpus, load_corpus, missing_corpus_message

NAME = "eval"


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        NAME,
        help="reproduce Table 3 (all systems on the 91 test texts)",
        description=(
            "Train on the 378 training texts of VEIL-500, run every system of the paper's "
            "Table 3 on the 91 test texts, and write results/<timestamp>/ with table3.md, "
            "table3.csv, examples.jsonl, run.json and report.html (results/latest points at the "
            "newest). "
            "Without VEIL-500 it says where it looked and runs the bundled demo."
        ),
        epilog="systems: " + ", ".join(ROW_KEYS) + ", all",
    )
    p.add_argument(
        "--systems",
        metavar="LIST",
        help="comma-separated systems to run, e.g. full,veil, or 'all' (default: every row but "
        + ", ".join(sorted(BY_NAME))
        + ", which run only when named)",
    )
    p.add_argument(
        "--planner", metavar="NAME", help="planner (default: [planner] name of the configuration)"
    )
    p.add_argument(
        "--parser",
        choices=("corpus", "envlex"),
        default="corpus",
        help="clauses for every row but 'Full model (envlex parser)' (default: corpus)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help="worker processes; results are identical to --jobs 1 (default: 2, or 1 on one CPU)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the texts on a Dask cluster: the scheduler's address (tcp://host:8786), or "
        "'local' for a LocalCluster of --jobs worker processes on this machine; results are "
        "identical to --jobs 1 (docs/evaluation.md)",
    )
    p.add_argument(
        "--corpus",
        metavar="DIR",
        help="VEIL-500 directory (default: $VEIL500_DIR, data/veil500/, ../shared/veil500/)",
    )
    p.add_argument(
        "--out", metavar="DIR", default="results", help="results root (default: results/)"
    )
    p.add_argument(
        "--cache-dir",
        metavar="DIR",
        help="plan cache directory (overrides [planner] cache_dir; '' turns it off)",
    )
    p.add_argument(
        "--no-model-cache",
        action="store_true",
        help="train the model even when a trained copy is cached",
    )
    p.add_argument(
        "--no-result-cache",
        action="store_true",
        help="run every row even when the result cache ([cache] results) has it from "
        "identical code, configuration, corpus and package versions",
    )
    p.add_argument(
        "--limit",
        type=int,
        metavar="N",
        help="only the first N test texts (a quick check; not Table 3)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if getattr(args, "jobs", None) is None:
        args.jobs = default_jobs()
    if args.jobs < 1:
        raise InputError(f"--jobs must be at least 1, not {args.jobs}")
    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit must be at least 1, not {args.limit}")
    overrides: dict[str, Any] = {}
    if args.cache_dir is not None:
        overrides["planner"] = {"cache_dir": args.cache_dir}
    config = load_config(getattr(args, "config", None), overrides)
    root = find_corpus(args.corpus)
    if root is None:
        if args.corpus:
            raise InputError(
                f"{args.corpus}: not a VEIL-500 directory (needs examples/ and test_ids.txt)"
            )
        print(f"envlex eval: {missing_corpus_message()}", file=sys.stderr)
        print("envlex eval: running the bundled demo instead (envlex demo).", file=sys.stderr)
        return print_demo(config, args.planner, as_json=False, quiet=args.quiet)

    directory: list[Path] = []

    def started(where: Path) -> None:
        directory.append(where)
        print(f"envlex eval: writing {where}", file=sys.stderr)

    corpus = load_corpus(root)
    try:
        result = evaluate(
            corpus,
            config,
            systems=args.systems,
            parser=args.parser,
            planner=args.planner,
            jobs=args.jobs,
            scheduler=getattr(args, "scheduler", None),
            out=args.out,
            model_cache=not args.no_model_cache,
            result_cache=not getattr(args, "no_result_cache", False),
            limit=args.limit,
            progress=not args.quiet and sys.stderr.isatty(),
            on_start=started,
        )
    except KeyboardInterrupt:
        where = directory[0] if directory else args.out
        print(f"envlex eval: interrupted; finished systems are in {where}", file=sys.stderr)
        raise
    from envlex.report.html import write_corpus_report

    if not args.quiet:
        print("envlex eval: writing report.html ...", file=sys.stderr)
    try:
        report = write_corpus_report(result.directory, corpus, config)
        print(f"envlex eval: report: {report} (open it in a browser)", file=sys.stderr)
    except OSError as exc:  # the results are written: say so rather than fail the run
        print(f"envlex eval: warning: cannot write report.html: {exc}", file=sys.stderr)
    sys.stdout.write(result.table_markdown)
    return 0
