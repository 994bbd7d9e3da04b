"""The closed word classes of envlex's shallow parser: determiners, prepositions, particles,
fillers, modals, number words and the household action verbs.

Small hand lists, read by :mod:`envlex.language.segment` (which cuts sentences into frames)
and :mod:`envlex.language.parse` (which reads the frames' arguments); WordNet's parts of
speech cover the open classes.
"""

from __future__ import annotations

DETERMINERS = frozenset(
    """a an the this that these those some any all every each both another other others my
    your his her its our their no few several much many more most half whole entire rest
    remaining either neither such same""".split()
)
NUMBERS = frozenset(
    """one two three four five six seven eight nine ten eleven twelve twenty thirty hundred
    first second third fourth couple dozen""".split()
)
PREPOSITIONS = frozenset(
    """on in into onto inside from to with of at near by under over above below beside
    besides next behind between through across along around toward towards off within upon
    against beneath underneath outside atop alongside among amongst via like onto beneath
    without thru for""".split()
)
#: Particles after a verb: the verbs with which each one is a particle even before a noun.
PARTICLES: dict[str, frozenset[str]] = {
    "on": frozenset({"turn", "switch", "toggle", "flip", "power"}),
    "off": frozenset({"turn", "switch", "shut", "toggle", "flip", "power", "wipe", "take"}),
    "up": frozenset(
        {
            "pick",
            "fill",
            "turn",
            "heat",
            "warm",
            "set",
            "clean",
            "hook",
            "plug",
            "light",
            "boot",
            "pull",
            "gather",
            "stack",
            "tidy",
            "fire",
            "open",
            "power",
            "scoop",
            "line",
            "wrap",
            "fold",
            "hang",
            "straighten",
            "mix",
        }
    ),
    "down": frozenset({"put", "set", "turn", "shut", "sit", "lay", "place", "wipe"}),
    "out": frozenset(
        {
            "take",
            "throw",
            "pour",
            "get",
            "pick",
            "empty",
            "find",
            "clean",
            "wipe",
            "put",
            "lay",
            "squeeze",
            "scoop",
            "pull",
            "rinse",
        }
    ),
    "away": frozenset({"put", "throw", "clear", "take", "move", "pack"}),
    "back": frozenset({"put", "bring", "place", "set", "turn", "move", "give"}),
    "over": frozenset({"turn", "hand", "flip"}),
    "in": frozenset({"plug", "pour", "put", "add", "fill"}),
}
CONJUNCTIONS = frozenset({"and", "or", "but", "&", "plus", "nor"})
#: Words skipped before a frame's verb ("Then, please put ..."), and adverbs inside frames.
FILLERS = frozenset(
    """then also finally next now please first firstly secondly thirdly lastly last
    afterwards afterward just again so simply carefully quickly slowly gently kindly
    immediately subsequently later meanwhile additionally okay ok oh well step robot
    eventually thereafter""".split()
)
ADVERBS = frozenset(
    """neatly there here together again too also carefully gently slowly quickly properly
    directly only already just please completely fully nicely evenly securely tightly
    immediately really very then now back around some away thoroughly firmly as""".split()
)
#: Ordinals that number the steps of a text ("Second, microwave it"), skipped before a
#: frame's verb only: in a noun phrase they stay ("the second cup").
STEP_ORDINALS = frozenset({"second", "third", "fourth", "fifth"})
SUBJECTS = frozenset({"you", "we", "i", "robot", "u"})
MODALS = frozenset(
    """should must will can could would need needs have has want wants try may might shall
    going gotta ought""".split()
)
#: Words between a subject or modal and the verb: "you should be able to", "would you
#: please", "would you mind (turning)", "could you kindly".
REQUEST_WORDS = frozenset({"to", "be", "able", "please", "also", "kindly", "mind"})
RELATIVES = frozenset({"that", "which", "who", "where", "whose", "whom"})
SENTENCE_END = frozenset({".", "!", "?", ";"})
BREAKS = frozenset({",", ":", "(", ")", "[", "]", "|", '"', "-", "/", "…", "–", "—", "*"})
TIME_UNITS: dict[str, float] = {
    "second": 1 / 60,
    "seconds": 1 / 60,
    "sec": 1 / 60,
    "secs": 1 / 60,
    "minute": 1.0,
    "minutes": 1.0,
    "min": 1.0,
    "mins": 1.0,
    "minuets": 1.0,
    "hour": 60.0,
    "hours": 60.0,
    "hr": 60.0,
    "hrs": 60.0,
}
NUMBER_WORDS = {
    "a": 1,
    "an": 1,
    "one": 1,
    "two": 2,
    "three": 3,
    "four": 4,
    "five": 5,
    "six": 6,
    "seven": 7,
    "eight": 8,
    "nine": 9,
    "ten": 10,
    "fifteen": 15,
    "twenty": 20,
    "thirty": 30,
    "few": 3,
    "couple": 2,
    "several": 5,
}

#: Household action verbs (base forms) read as verbs wherever a segment starts, even after
#: "and": most household nouns are also WordNet verbs ("bowl", "pot"), so WordNet alone
#: cannot tell "take the cup and bowl" from "take the cup and place it".
ACTION_VERBS = frozenset(
    """put take place turn pour fill get pick bring open grasp grab make add move throw
    arrange cook prepare remove find serve wait boil empty set scoop close go connect play
    drizzle use dump clean collect plug gather change replace give squeeze heat toggle look
    eject distribute clear stack wash insert drop let press switch keep hold carry leave
    start stir mix rinse dry sprinkle spread hand fetch shut push pull lift grasp release
    return walk rotate organize rearrange tidy discard dispose store transfer load unload
    unplug hook scrub wipe sweep vacuum check ensure select watch bake fry toast warm chill
    cool freeze melt slice cut peel chop crack squirt pump sit lay lower raise
    hang fold tap attach detach apply activate deactivate begin stop finish continue face
    position align slide shake spray bring lock unlock flip reach navigate approach head
    inspect locate retrieve obtain acquire deliver offer""".split()
)  # Not "microwave", "drink", "eat": "put it in the microwave", "grab food and drink".
