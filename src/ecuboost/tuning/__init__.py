"""Automated tuning (thesis chapters 3 and 4): identification from duty steps, IMC-PID, feedforward, verification.

See docs/tuning.md. ``identify`` and ``imc`` stand alone; ``tune.tune`` runs the whole procedure.
"""
