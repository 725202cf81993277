"""The HIL bench: the plant, ECU and driver peers over python-can, their runners, and whole experiments.

``peer``/``ecu``/``plant``/``driver`` are the peers, ``realtime`` and ``lockstep`` run them,
``serve`` runs one peer as a process, ``scenario`` turns a scenario file into bench inputs,
``bench`` runs and evaluates a whole experiment, ``metrics`` and ``plot`` report it.
"""
