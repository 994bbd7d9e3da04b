"""Evaluation: metrics, baselines and the Table 3 experiment."""
