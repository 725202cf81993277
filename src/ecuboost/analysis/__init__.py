"""Model-discrepancy analysis: where the simulation disagrees with measured data, why, and the gain of fixing it.

loading -> model -> submodels -> effects -> selection (stepwise, judged on held-out data) -> extend -> residuals /
report (docs/analysis.md).
"""
