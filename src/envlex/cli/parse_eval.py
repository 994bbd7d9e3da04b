"""``envlex parse-eval``: agreement of envlex's parser with the corpus parse of VEIL-500.

Per text, the predicted and corpus clauses are compared as multisets:

* verbs, compared by WordNet verb lemma (the corpus writes surface verbs: "Take", "filling");
* argument heads: the head word of every object description, lower-cased, noun lemma;

matched items are summed over texts (micro average) into precision, recall and F1. A text is
*exactly segmented* when it has as many clauses as the corpus parse with the same verb lemma
sequence. The envlex parse is reduced without an environment (every branch taken), as the
corpus parse lists every frame.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from envlex.language.clause import Clause


@dataclass(frozen=True)
class Agreement:
    """Counts of one comparison (add them up over texts)."""

    texts: int = 0
    clauses_gold: int = 0
    clauses_pred: int = 0
    verbs_matched: int = 0
    heads_gold: int = 0
    heads_pred: int = 0
    heads_matched: int = 0
    exact: int = 0

    def __add__(self, other: Agreement) -> Agreement:
        return Agreement(*(a + b for a, b in zip(_astuple(self), _astuple(other), strict=True)))

    def summary(self) -> dict[str, float | int]:
        """The figures reported by ``parse-eval --json``."""
        return {
            "texts": self.texts,
            "clauses_gold": self.clauses_gold,
            "clauses_pred": self.clauses_pred,
            "verb_precision": _ratio(self.verbs_matched, self.clauses_pred),
            "verb_recall": _ratio(self.verbs_matched, self.clauses_gold),
            "verb_f1": _f1(self.verbs_matched, self.clauses_pred, self.clauses_gold),
            "argument_head_f1": _f1(self.heads_matched, self.heads_pred, self.heads_gold),
            "texts_exact_segmentation": _ratio(self.exact, self.texts),
        }


def _astuple(a: Agreement) -> tuple[int, ...]:
    return (
        a.texts,
        a.clauses_gold,
        a.clauses_pred,
        a.verbs_matched,
        a.heads_gold,
        a.heads_pred,
        a.heads_matched,
        a.exact,
    )


def _ratio(a: int, b: int) -> float:
    return round(a / b, 4) if b else 0.0


def _f1(matched: int, pred: int, gold: int) -> float:
    return round(2 * matched / (pred + gold), 4) if pred + gold else 0.0


def verb_key(verb: str) -> str:
    """A verb compared by its WordNet lemma."""
    from envlex.language.lexical import lemma

    return lemma(verb.lower(), "v")


def head_key(word: str) -> str:
    """A description head compared by its lower-cased WordNet noun lemma."""
    from envlex.language.lexical import lemma

    return lemma(word.lower(), "n")


def _matched(a: Iterable[str], b: Iterable[str]) -> int:
    return sum((Counter(a) & Counter(b)).values())


def compare(pred: Sequence[Clause], gold: Sequence[Clause]) -> Agreement:
    """The agreement counts of one text's predicted clauses with its corpus clauses."""
    pv = [verb_key(c.verb) for c in pred]
    gv = [verb_key(c.verb) for c in gold]
    ph = [head_key(d.head) for c in pred for d in c.descriptions if d.head]
    gh = [head_key(d.head) for c in gold for d in c.descriptions if d.head]
    return Agreement(
        texts=1,
        clauses_gold=len(gold),
        clauses_pred=len(pred),
        verbs_matched=_matched(pv, gv),
        heads_gold=len(gh),
        heads_pred=len(ph),
        heads_matched=_matched(ph, gh),
        exact=int(pv == gv),
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "parse-eval",
        help="compare envlex's parser with the corpus parse of VEIL-500",
        description="Parse the text of every VEIL-500 example with envlex's shallow parser "
        "and compare the clauses with the corpus parse: verb and argument-head F1 (multisets "
        "per text, micro-averaged) and the share of exactly segmented texts.",
    )
    p.add_argument("--corpus", metavar="DIR", help="VEIL-500 directory (default: looked up)")
    p.add_argument(
        "--split",
        choices=("all", "train", "test"),
        default="all",
        help="which examples to compare (default: all 469)",
    )
    p.add_argument(
        "--conjunction-split",
        action="store_true",
        help="split coordinated objects into one clause each (the paper's appendix; off by "
        "default, as in the corpus parse)",
    )
    p.add_argument(
        "--unlabelled",
        action="store_true",
        help="instead, parse the 650 texts of reference/unlabelled_texts.xml and "
        "report how many yield a clause, exceptions and texts per second",
    )
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.add_argument(
        "--show",
        type=int,
        default=0,
        metavar="N",
        help="also print the first N texts whose segmentation differs",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from envlex.language.parse import SPLIT_CONJUNCTIONS, parse_graph, reduce_graph
    from envlex.world.veil import load_corpus

    corpus = load_corpus(args.corpus)
    if args.unlabelled:
        return _print(unlabelled_figures(corpus.root, quiet=args.quiet), args.json)
    ids = {"all": corpus.all_ids, "train": corpus.train_ids, "test": corpus.test_ids}[args.split]
    total = Agreement()
    shown = 0
    bar = tqdm(
        ids,
        desc="parse-eval",
        unit="text",
        file=sys.stderr,
        disable=args.quiet or not sys.stderr.isatty(),
    )
    for i in bar:
        ex = corpus[i]
        graph = parse_graph(
            ex.text, split_conjunctions=True if args.conjunction_split else None
        )
        pred = reduce_graph(graph)
        gold = [c.clause for c in ex.clauses]
        agreement = compare(pred, gold)
        total = total + agreement
        if args.show and shown < args.show and not agreement.exact:
            shown += 1
            print(
                f"[{i}] {ex.text}\n  corpus: {' '.join(str(c) for c in gold)}\n"
                f"  envlex: {' '.join(str(c) for c in pred)}",
                file=sys.stderr,
            )
    summary: dict[str, object] = dict(total.summary())
    split_used = args.conjunction_split or SPLIT_CONJUNCTIONS
    # The same comparison with the other setting of the appendix's conjunction splitting,
    # which the corpus parse does not do, shows what it costs in agreement.
    other = Agreement()
    for i in ids:
        ex = corpus[i]
        pred = reduce_graph(parse_graph(ex.text, split_conjunctions=not split_used))
        other = other + compare(pred, [c.clause for c in ex.clauses])
    key = "without_conjunction_split" if split_used else "with_conjunction_split"
    summary[key] = other.summary()
    return _print(summary, args.json)


def _print(summary: dict[str, object], as_json: bool) -> int:
    if as_json:
        print(json.dumps(summary))
    else:
        for key, value in summary.items():
            print(f"{key:26s} {value}")
    return 0


def unlabelled_figures(root: Path, quiet: bool = True) -> dict[str, object]:
    """Parse every text of ``reference/unlabelled_texts.xml`` under the corpus ``root``."""
    import time

    from tqdm import tqdm

    from envlex.errors import InputError
    from envlex.language.parse import parse, read_unlabelled_texts

    path = root / "reference" / "unlabelled_texts.xml"
    if not path.is_file():
        raise InputError(f"{path}: no such file (the corpus' reference/unlabelled_texts.xml)")
    texts = read_unlabelled_texts(path)
    parse("warm up")  # load WordNet before the clock starts
    with_clause = errors = 0
    start = time.perf_counter()
    for text in tqdm(
        texts,
        desc="unlabelled",
        unit="text",
        file=sys.stderr,
        disable=quiet or not sys.stderr.isatty(),
    ):
        try:
            with_clause += bool(parse(text))
        except Exception:  # noqa: BLE001 - counted: the parser must never raise
            errors += 1
    seconds = time.perf_counter() - start
    return {
        "texts": len(texts),
        "with_clause": with_clause,
        "share_with_clause": _ratio(with_clause, len(texts)),
        "exceptions": errors,
        "texts_per_second": round(len(texts) / seconds, 1) if seconds else None,
    }


try:  # the benchmark registry is optional for the command itself
    from envlex.bench import BenchContext, benchmark
except ImportError:  # pragma: no cover
    pass
else:

    @benchmark("parser", help="envlex's shallow parser on reference/unlabelled_texts.xml")
    def bench_parser(ctx: BenchContext) -> None:
        """Seconds per text of parse() on a sample of the unlabelled texts (default all)."""
        import random
        import time

        from envlex.language.parse import parse, read_unlabelled_texts
        from envlex.world.veil import require_corpus

        texts = read_unlabelled_texts(require_corpus() / "reference" / "unlabelled_texts.xml")
        n = min(ctx.sample_size(len(texts)), len(texts))
        sample = random.Random(ctx.seed).sample(texts, n) if n < len(texts) else texts
        parse("warm up")  # load WordNet before the clock starts
        seconds = []
        for text in ctx.progress(sample, "parser", total=len(sample)):
            start = time.perf_counter()
            parse(text)
            seconds.append(time.perf_counter() - start)
        ctx.timings("parse per text", seconds)
        ctx.note("texts_per_second", round(len(seconds) / sum(seconds), 1) if seconds else None)
