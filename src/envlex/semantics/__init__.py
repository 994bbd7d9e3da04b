"""Semantics: logical forms, the anchored lexicon, and the environment-driven search."""
