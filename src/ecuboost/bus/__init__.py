"""The HIL bus: DBC contract, codec, E2E checks, and the plant, ECU and driver peers over python-can.

``database`` loads the DBC, ``codec`` encodes frames, ``validation`` checks received ones,
``link`` is a peer's reconnecting bus, ``peer``/``ecu``/``plant``/``driver`` are the peers,
``realtime`` and ``lockstep`` run them, ``record`` turns a bus log into measured data and
``bench`` runs a whole experiment.
"""
