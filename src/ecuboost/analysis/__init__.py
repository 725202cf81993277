"""Model-discrepancy analysis: where the simulation disagrees with measured data, why, and the gain of fixing it.

loading (CSV / CAN logs -> Dataset) -> compare (submodels on the data's inputs, free parameters fitted)
-> effects (catalogue: estimate, extend, judge on held-out data) -> extend (greedy selection)
-> residuals / report (JSON, markdown + PNG, extended model TOML). synth makes data with hidden effects.
"""
