"""Model-discrepancy analysis: where the simulation disagrees with measured data, why, and the gain of fixing it.

loading -> model -> submodels -> effects -> extend (selection) -> residuals / report (docs/analysis.md).
"""
