"""DMPState, the snapshot of a DMP: its dict form shares nothing with it (the files:
test_dmp_state_file.py)."""

from __future__ import annotations

from dmp_demo import learned_state as _state


def test_to_dict_shares_nothing_with_the_state() -> None:
    """Found by a property test of the state files: to_dict() handed out the state's own
    phase_source."""
    state = _state()
    d = state.to_dict()
    d["phase_source"]["params"]["coupling"] = -1.0
    d["phase_source"]["alpha"][0] = "x"
    assert state.phase_source["params"]["coupling"] == 20.0
    assert state.to_dict()["phase_source"]["alpha"][0] != "x"
