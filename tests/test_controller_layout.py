"""The controller's index constants are the positions of their slots in the layouts derived from the spec."""

from ecuboost.controller import layout


def test_every_header_state_and_output_slot_has_its_explicit_index():
    header = {name: i for i, name in enumerate(layout.HEADER_NAMES)}
    state = {name: i for i, (name, *_) in enumerate(layout.STATE_SLOTS)}
    outputs = {name: i for i, (name, *_) in enumerate(layout.OUTPUT_SLOTS)}
    for prefix, slots in (("P_", header), ("S_", state), ("OUT_", outputs)):
        defined = {name[len(prefix):]: value for name, value in vars(layout).items()
                   if name.startswith(prefix) and name[len(prefix):].isupper() and isinstance(value, int)
                   and name not in ("S_LEARNED", "OUT_LEN")}
        assert defined == slots, prefix
