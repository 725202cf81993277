"""Test oracles of the catalogue effects, one module per effect family, by effect name in ORACLES.

An oracle draws the hidden parameters the analysis must detect (``draw``), the plant-file overrides that hide them
in the plant simulation (``plant_knobs``) and says whether an estimate matches the truth (``matches``):
``ORACLES["position_dynamics"].draw(rng, nominal, "asymmetric")``.
"""


class Oracle:
    """What the tests hide of one effect and how close an estimate must come; subclasses set ``name``."""

    name = ""

    def draw(self, rng, nominal):
        """Hidden parameters at a magnitude the analysis must detect (for the tests): a sign, then draw_signed."""
        return self.draw_signed(rng, float(rng.choice((-1.0, 1.0))), nominal)

    def draw_signed(self, rng, sign, nominal):
        """Hidden parameters drawn from the seeded ``rng``, changing the nominal model in direction ``sign``."""
        raise NotImplementedError

    def plant_knobs(self, parameters) -> dict:
        """Plant-file overrides ('section.key' -> value) that hide the effect in the plant simulation."""
        raise ValueError(f"effect {self.name!r} has no plant knob")

    def matches(self, truth, parameters, fs_hz) -> bool:
        """Whether estimated ``parameters`` match the hidden ``truth`` within the tests' tolerance."""
        raise NotImplementedError


from oracles import feedforward, position, pressure, pulsation, sensor  # noqa: E402,F401  (the oracle classes)


def named(cls):
    """``cls`` and its subclasses, those that name an effect."""
    return ([cls] if cls.name else []) + [leaf for sub in cls.__subclasses__() for leaf in named(sub)]


ORACLES = {cls.name: cls() for cls in named(Oracle)}
"""Effect name -> its oracle."""
