"""``envlex new-verbs``: the new-verb protocol on the development split of the training texts.

Every verb with at least 8 aligned clauses in the fit part is hidden in turn (its lexicon
entries and every statistic keyed by it removed) and its development clauses are predicted
from their recorded start environments; the same clauses with the verb known are the
control. Reads no test text. See ``envlex.evaluation.new_verbs`` and docs/model.md.

With ``--relatives``, no verb is hidden: each development clause of a verb listed in the
relatives file is said with each of its relatives (verbs no training text uses: "snatch" for
"grab") and compared with the verb as written (``envlex.evaluation.relatives``).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from envlex.errors import InputError

NAME = "new-verbs"


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        NAME,
        help="how well verbs unseen in training are mapped (training texts only)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Columns: clauses; mapped = share with Jaccard(chosen, demonstrated) >= 0.5; "
        "exact = share equal to the demonstrated postcondition; END = mean clause END after "
        "planning and simulating; each with the verb hidden and known (control).",
    )
    p.add_argument("--json", action="store_true", help="print the whole report as JSON")
    p.add_argument(
        "--min-clauses",
        type=int,
        default=8,
        metavar="N",
        help="hide verbs with at least N aligned clauses in the fit part (default: 8; not "
        "with --relatives, which says every dev clause of a listed verb)",
    )
    p.add_argument("--planner", metavar="NAME", help="planner name (default: [planner] name)")
    p.add_argument(
        "--variant",
        choices=("full", "no-env"),
        default="full",
        help="CRF weights to rank with (default: full)",
    )
    p.add_argument(
        "--backoff",
        action="store_true",
        help="the envlex system's verb back-off: a hidden verb also gets the lexicon entries "
        "of its nearest known verbs (WordNet)",
    )
    p.add_argument(
        "--backoff-penalty",
        type=float,
        metavar="X",
        help="with --backoff: score taken off a borrowed form per unit of missing relatedness "
        "(default: [envlex] backoff_penalty)",
    )
    p.add_argument(
        "--ranker",
        action="store_true",
        help="the envlex system's sparse ranker orders the candidates (its indicators of the "
        "hidden verb set to 0; a hidden verb's candidates go to its unseen-verb ranker, fit "
        "again without that verb's clauses); with [envlex] mbr it chooses by expected Jaccard",
    )
    p.add_argument(
        "--relatives",
        nargs="?",
        const="",
        metavar="FILE",
        help="hide no verb: say each development clause of a verb in FILE's [relatives] table "
        "with each of its relatives instead (default FILE: data/verb_relatives.toml; a "
        "relative some training text uses is skipped) and compare with the verb as written",
    )
    p.add_argument(
        "--corpus", metavar="DIR", help="VEIL-500 directory (default: found automatically)"
    )
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="retrain the dev model and compute the report, even when the model cache and the "
        "result cache ([cache] results) have them",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help="worker processes; the report is identical to --jobs 1 (default: 2, or 1 on one "
        "CPU)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from envlex.config import load_config
    from envlex.pipeline.new_verbs import new_verbs
    from envlex.workers import default_jobs
    from envlex.world.veil import load_corpus

    if args.backoff_penalty is not None and not args.backoff_penalty >= 0:
        raise InputError(f"--backoff-penalty must be a number >= 0, not {args.backoff_penalty}")
    if args.min_clauses < 1:
        raise InputError(f"--min-clauses must be at least 1, not {args.min_clauses}")
    relatives = None
    if args.relatives is not None:
        from envlex.evaluation.relatives import RELATIVES_FILE, read_relatives

        relatives = read_relatives(args.relatives or RELATIVES_FILE)
    jobs = default_jobs() if args.jobs is None else args.jobs
    if jobs < 1:
        raise InputError(f"--jobs must be at least 1, not {jobs}")
    report = new_verbs(
        load_corpus(args.corpus),
        load_config(getattr(args, "config", None)),
        planner=args.planner,
        cache=not args.no_cache,
        min_clauses=args.min_clauses,
        variant=args.variant,
        progress=not args.quiet,
        backoff=args.backoff,
        backoff_penalty=args.backoff_penalty,
        jobs=jobs,
        ranker=args.ranker,
        relatives=relatives,
    )
    if args.json:
        print(json.dumps(report.to_json(), indent=2, sort_keys=True))
    else:
        sys.stdout.write(format_report(report.to_json()))
    return 0


def format_report(data: dict[str, Any]) -> str:
    """The per-verb table and the overall line, as text (the relatives report's rows are
    ``relative/verb``, its first side the relative's)."""
    meta = data["meta"]
    relatives = meta.get("protocol") == "relatives"
    side = "relative" if relatives else "hidden"
    first = "relative/verb" if relatives else "verb"
    w = max([len(first), len("overall"), *map(len, data["per_verb"])])
    head = (
        f"{first:<{w}} {'clauses':>7}  {'mapped':>6} {'exact':>5} {'END':>5}"
        f"   {'known: mapped':>13} {'exact':>5} {'END':>5}"
    )
    lines = [head, "-" * len(head)]

    def row(name: str, f: dict[str, Any]) -> str:
        h, k = f["hidden"], f["known"]
        return (
            f"{name:<{w}} {f['clauses']:>7}  {h['mapped']:>6.2f} {h['exact']:>5.2f}"
            f" {h['end']:>5.2f}   {k['mapped']:>13.2f} {k['exact']:>5.2f} {k['end']:>5.2f}"
        )

    for verb, f in data["per_verb"].items():
        if f["clauses"]:
            lines.append(row(verb, f))
    lines.append("-" * len(head))
    overall = data["overall"]
    lines.append(row("overall", overall))
    lines.append("")
    lines.append(
        f"{side} END / known END = {overall['end_ratio']:.2f}; chosen with the {side} verb from: "
        + ", ".join(f"{k} {v}" for k, v in overall["hidden"]["sources"].items())
    )
    if relatives:
        what = f"{meta['relatives']} relatives of verbs in the file"
        if meta["skipped_relatives"]:
            what += f" ({', '.join(meta['skipped_relatives'])} skipped: a training text uses it)"
        if meta["without_the_verb_in_text"]:
            what += f"; {meta['without_the_verb_in_text']} clauses left out (verb not in text)"
    else:
        what = f"verbs with >= {meta['min_clauses']} aligned fit clauses: {len(data['per_verb'])}"
    lines.append(
        f"dev split: {meta['fit_texts']} fit, {meta['dev_texts']} dev texts (training texts "
        f"only); {what}"
        + (
            f" ({', '.join(meta['verbs_without_dev_clauses'])} without dev clauses)"
            if meta["verbs_without_dev_clauses"]
            else ""
        )
    )
    return "\n".join(lines) + "\n"
