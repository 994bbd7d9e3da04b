"""The synthetic large homes of ``make bench``'s scale benchmark."""

from __future__ import annotations

from envlex.bench.planner_table import choose_default
from envlex.bench.run import import_rows
from envlex.bench.scale import replicated, with_boxes
from envlex.config import PROJECT_ROOT
from envlex.world.envfile import read_environment_file
from envlex.world.naming import naming

HOME = read_environment_file(PROJECT_ROOT / "data" / "demo" / "env-home.json")


def test_replicated_home_has_ten_times_the_objects_with_their_relations() -> None:
    big = replicated(HOME, 10)
    assert len(big.objects) >= 10 * len(HOME.objects)
    assert len({o.name for o in big.objects}) == len(big.objects)
    assert len(big.atoms) >= 10 * len([a for a in HOME.atoms if "Stove" not in str(a)])
    names = {o.name for o in big.objects}
    assert {"Mug_101", "Tv_101", "Tv_101PowerButton", "Counter_101"} <= names
    assert not any(n.startswith("StoveKnob_1") and n != "StoveKnob_1" for n in names)
    # a copied television's buttons are wired to the copy
    facts = naming(big).statics
    assert ("power-button", "tv_101powerbutton") in facts


def test_extra_boxes_stand_on_the_counter() -> None:
    env = with_boxes(HOME, 25)
    assert len(env.objects) == len(HOME.objects) + 25
    assert sum(1 for a in env.atoms if a.pred == "On" and a.args[1] == "Counter_1") == 25 + sum(
        1 for a in HOME.atoms if a.pred == "On" and a.args[1] == "Counter_1"
    )


def test_the_default_rule_of_the_planner_table() -> None:
    def row(name: str, rate: float, ratio: float | None, cpu: float) -> dict:
        return {"planner": name, "reached_rate": rate, "length_ratio": ratio, "median_cpu_s": cpu}

    rows = [
        row("slow", 1.0, 1.0, 0.3),
        row("fast-but-long", 1.0, 1.2, 0.01),
        row("fast-but-misses", 0.9, 1.0, 0.01),
        row("chosen", 0.99, 1.1, 0.05),
    ]
    assert choose_default(rows) == "chosen"
    assert choose_default(rows[1:3]) is None


def test_import_profile_lists_deep_third_party_packages() -> None:
    # `python -X importtime` nests by two spaces a level: nltk, imported four levels below
    # envlex.pipeline, is listed with its own cost; deeper envlex and stdlib modules are not
    out = "\n".join(
        [
            "import time: self [us] | cumulative | imported package",
            "import time:      2208 |     366227 |         nltk",  # depth 4
            "import time:       300 |      40000 |     json",
            "import time:       100 |      30000 |     envlex.model.stats",
            "import time:      3864 |     370090 |   envlex.language.lexical",
            "import time:       400 |     805305 | envlex.pipeline",
            "import time:       900 |       5000 | envlex.cli",
        ]
    )
    rows = import_rows(out)
    assert rows[0] == (0.810305, "(all imports)")
    assert (0.370090, "  envlex.language.lexical") in rows
    assert rows[-1] == (0.366227, "(package) nltk")
    assert not any("json" in n or "stats" in n for _, n in rows)
