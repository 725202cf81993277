"""Automated tuning (thesis chapters 3 and 4): identification, IMC-PID, feedforward, verification (docs/tuning.md)."""
