"""The rows of Table 3: our key for each system, its label and the paper's figures."""

from __future__ import annotations

from dataclasses import dataclass, replace

from envlex.errors import InputError
from envlex.model.envlex_parts import ABLATIONS, EnvlexParts, ablation_label

#: Rows run only when named (or with ``all``): re-alignment, off in envlex, needs a model of
#: its own, about 2.5 minutes of a cold ``make eval``'s training, for a row that measured a
#: loss (docs/evaluation.md).
BY_NAME: frozenset[str] = frozenset({"envlex-realign"})


@dataclass(frozen=True)
class Row:
    """One line of Table 3: our key for it, its label, the paper's figures, the parser used."""

    key: str
    label: str
    paper_ied: str = ""
    paper_end: str = ""
    parser: str = "corpus"
    reproduced: bool = True
    # run when no system is named (``all`` runs every row)
    default: bool = True


#: Table 3 in the paper's order, plus the row for envlex's own parser and the planning ceiling
#: (each test clause's demonstrated postcondition, planned as the model rows plan).
ROWS: tuple[Row, ...] = (
    Row("chance", "Chance", "0.3", "0.5"),
    Row("templates", "Manually Defined Templates", "2.5", "1.8"),
    Row("ubl", "UBL-Best Parse (Kwiatkowski et al. 2010)", "5.3", "6.9"),
    Row("veil", "VEIL (Misra et al. 2014)", "14.8", "20.7"),
    Row("train-only", "Model with only train-time lexicon induction", "20.8", "26.8"),
    Row("test-only", "Model with only test-time lexicon induction", "21.9", "25.9"),
    Row("full", "Full model", "22.3", "28.8"),
    Row("no-env", "Full model without environment features", "16.0", "16.6"),
    Row("full-envlex", "Full model (envlex parser)", parser="envlex"),
    Row("oracle", "Oracle: demonstrated postconditions"),
    # the envlex system and one row per part flipped; labels name the default [envlex] parts
    *(
        Row(key, ablation_label(key, EnvlexParts()), default=key not in BY_NAME)
        for key in ABLATIONS
    ),
    Row("oracle-realized", "Oracle: demonstrated postconditions, realized from demonstrations"),
)
#: The envlex rows (:data:`envlex.model.envlex_parts.ABLATIONS`).
ENVLEX_ROWS: tuple[str, ...] = tuple(ABLATIONS)
ROW_KEYS: tuple[str, ...] = tuple(r.key for r in ROWS)
MODEL_VARIANTS: dict[str, str] = {
    "train-only": "train-only",
    "test-only": "test-only",
    "full": "full",
    "no-env": "no-env",
    "full-envlex": "full",
}
CSV_COLUMNS: tuple[str, ...] = (
    "system",
    "ied",
    "end",
    "paper_ied",
    "paper_end",
    "texts",
    "seconds",
)


def select_rows(spec: str | None, parser: str = "corpus") -> tuple[Row, ...]:
    """The rows named in a comma list (every default row when empty, every row for ``all``),
    in table order; ``parser`` replaces the corpus parse of every row but the envlex-parser
    one."""
    if parser not in ("corpus", "envlex"):
        raise InputError(f"unknown parser {parser!r} (known: corpus, envlex)")
    wanted = [w.strip() for w in (spec or "").split(",") if w.strip()]
    if "all" in wanted:
        wanted = [w for w in wanted if w != "all"] + list(ROW_KEYS)
    unknown = [w for w in wanted if w not in ROW_KEYS]
    if unknown:
        raise InputError(f"unknown system(s) {', '.join(unknown)}; known: {', '.join(ROW_KEYS)}")
    rows = [r for r in ROWS if r.key in wanted or (not wanted and r.default)]
    return tuple(replace(r, parser=parser) if r.parser == "corpus" else r for r in rows)
