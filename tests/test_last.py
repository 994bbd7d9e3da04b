"""The one-value memo keyed by identity (world/last.py)."""

from __future__ import annotations

from envlex.world.last import LastByIdentity


def test_the_last_keys_value_is_kept_and_an_equal_key_that_is_another_object_is_not() -> None:
    memo: LastByIdentity[list[int]] = LastByIdentity()
    made: list[int] = []

    def make() -> list[int]:
        made.append(1)
        return [len(made)]

    a, b = [1, 2], [1, 2]  # equal, not the same object
    first = memo.get((a, None), make)
    assert memo.get((a, None), make) is first and len(made) == 1
    assert memo.get((b, None), make) == [2]  # another object: made again
    assert memo.get((a, None), make) == [3]  # only the last key is kept
    assert memo.get((a,), make) == [4]  # a key of another length
