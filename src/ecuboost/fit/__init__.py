"""The user's engine as the plant: fit the simulator's physical parameters to logged records (``ecuboost fit``).

``pipeline.fit_records`` ranks the candidates of ``parameters`` by what the record identifies
(``estimate``), fits those by regularised least squares on every logged output of the compiled plant
driven by the logged inputs (``drive``), and judges the fit held out against the nominal model and a
black-box baseline (``figures``, ``baseline``); ``modelfile`` writes the plant file. Method: docs/fit.md.
"""
