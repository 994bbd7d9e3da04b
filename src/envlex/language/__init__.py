"""Language: clauses, tokenizing and WordNet, the shallow parser, grounding of descriptions."""
