"""envlex: environment-driven lexicon induction for high-level instructions.

The pipeline, one subpackage a stage: ``language`` (text → clauses, grounding),
``semantics`` (logical forms, lexicon, search), ``model`` (features, CRF, inference),
``planning`` (PDDL compiler, planners), ``world`` (environments, simulator, corpus),
``evaluation`` (metrics, baselines, experiments).
"""

__version__ = "0.1.0"
