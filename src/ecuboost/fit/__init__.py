"""The user's engine as the plant: fit the simulator's physical parameters to logged records (``ecuboost fit``).

Method: docs/fit.md.
"""
