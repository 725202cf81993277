"""Model-discrepancy analysis: where the simulation disagrees with measured data, why, and the gain of fixing it.

loading (CSV / CAN logs -> Dataset) -> model (the frozen analysis model, from the plant file)
-> submodels (run on the data's inputs, free parameters fitted) -> effects (one class per catalogue
effect: estimate, model change, model-file knob) -> selection (stepwise, judged on held-out data)
-> extend (passes, structure check) -> residuals / report (JSON, markdown + PNG, extended model TOML).
"""
