"""wiping.adaptation.tilt: the tilt DOFs of a real PeriodicDMP learn the estimated normal's tilt
(eq. (24)), limited in rate, predicted ahead, and repeat while contact is lost."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping.adaptation.base import Observation
from wiping.adaptation.normal import OrientationParams, normal_from_tilt, tilt_from_normal
from wiping.adaptation.tilt import TiltLearning
from wiping.dmp import DMPParams, PeriodicDMP
from wiping.errors import ConfigError

DT = 0.004
OMEGA = math.pi
PARAMS = OrientationParams(normal="estimated")


def setup(lead_s: float = 0.0) -> tuple[PeriodicDMP, list[TiltLearning], Observation]:
    dmp = PeriodicDMP(DMPParams(p_init=0.05), goal=np.zeros(5), omega=OMEGA)
    dmp.set_mode(range(5), "repeat")
    laws = [TiltLearning(PARAMS, k, dof, lead_s) for k, dof in ((0, 3), (1, 4))]
    for law in laws:
        law.start(dmp)
    obs = Observation(0.0, DT, 0.0, OMEGA, np.zeros(3), 6.0, np.zeros(3))
    return dmp, laws, obs


def tick(dmp: PeriodicDMP, laws: list[TiltLearning], obs: Observation, n: np.ndarray) -> None:
    obs.direction = n
    y, yd, ydd, e = (np.zeros(5) for _ in range(4))
    for law in laws:
        st = law.step(obs)
        assert st.reference is not None
        y[law.dof], yd[law.dof], ydd[law.dof] = st.reference
    dmp.update(y, yd, ydd, e)
    dmp.step(DT)


def profile(phase: float) -> np.ndarray:
    """A periodic normal: ±15° about y and 5° about x, like a curved table under the stroke."""
    return normal_from_tilt(math.radians(5.0), math.radians(15.0) * math.sin(phase))


def test_start_takes_the_tilt_dofs_over_in_learn_mode() -> None:
    dmp, _, _ = setup()
    assert dmp.modes == ("repeat", "repeat", "repeat", "learn", "learn")
    assert dmp.P[3:].max() == pytest.approx(0.05)


def test_a_constant_tilt_is_learned_at_the_rate_limit() -> None:
    dmp, laws, obs = setup()
    n = normal_from_tilt(0.0, math.radians(20.0))
    rates = []
    for _ in range(2500):
        before = float(laws[1]._limited)
        tick(dmp, laws, obs, n)
        rates.append(abs(laws[1]._limited - before) / DT)
    assert max(rates) == pytest.approx(math.radians(PARAMS.max_tilt_rate_deg_s))
    assert dmp.y[4] == pytest.approx(math.radians(20.0), abs=math.radians(0.3))
    assert abs(dmp.y[3]) < 1e-9


def test_a_periodic_profile_repeats_and_survives_contact_loss() -> None:
    """The learned profile is in phase with the normal; while the pad is off the table (the
    estimate held at its last value) the DOFs repeat what they learned — weights frozen, the
    tilt still the profile's — and learn again afterwards."""
    dmp, laws, obs = setup(lead_s=2.0 / (2.0 * math.pi * PARAMS.reference_hz))  # the filter's
    per = round(2 * math.pi / OMEGA / DT)
    # the DMP's output after the step of tick k is at the phase of tick k + 1
    truth = np.array([tilt_from_normal(profile(p)) for p in OMEGA * DT * np.arange(1, per + 1)])
    history, held = [], profile(0.0)
    lost = range(10 * per + 100, 10 * per + 200)
    for k in range(12 * per):
        obs.in_contact = k not in lost
        if obs.in_contact:
            held = profile(dmp.phase)
        tick(dmp, laws, obs, held)
        history.append(dmp.y[3:5].copy())
        if k == lost[0]:
            assert dmp.modes[3:] == ("repeat", "repeat")
    assert dmp.modes[3:] == ("learn", "learn")
    h = np.array(history)
    # learning resumes resume_s after contact is back, not at once
    assert laws[0].resume_s == pytest.approx(3 * (1 / (2 * math.pi * 5) + 2 / (2 * math.pi * 5)))
    during = h[lost[0] : lost[-1] + 1] - truth[101:201]
    assert np.max(np.abs(during)) < math.radians(1.0)
    after = h[lost[-1] + 1 : lost[-1] + 300] - truth[201:500]
    assert np.max(np.abs(after)) < math.radians(1.0)
    # in phase with the profile (the filter's 64 ms would show as ≈ 15° · sin(Ω τ) = 3°)
    assert np.max(np.abs(h[11 * per :] - truth)) < math.radians(1.0)


def test_weights_do_not_change_while_contact_is_lost() -> None:
    dmp, laws, obs = setup()
    for _ in range(300):
        tick(dmp, laws, obs, profile(dmp.phase))
    obs.in_contact = False
    tick(dmp, laws, obs, profile(dmp.phase))
    before = dmp.weights[3:].copy()
    for _ in range(100):
        tick(dmp, laws, obs, profile(dmp.phase))
    np.testing.assert_array_equal(dmp.weights[3:], before)


def test_the_lead_predicts_the_reference_ahead() -> None:
    """With the filter's delay τ as lead, a slow ramp's reference is ahead of the filter."""
    _, laws, obs = setup(lead_s=0.05)
    obs.direction = np.array([0.0, 0.0, 1.0])
    laws[1].step(obs)
    law = laws[1]
    for k in range(400):
        obs.direction = normal_from_tilt(0.0, 0.2 * k * DT)  # 0.2 rad/s
        st = law.step(obs)
    assert st.reference is not None
    y_ref, yd_ref, _ = st.reference
    assert yd_ref == pytest.approx(0.2, rel=5e-3)
    assert y_ref == pytest.approx(law._filter.value + 0.05 * law._filter.rate, rel=1e-9)
    assert y_ref > law._filter.value


def test_bad_component_and_lead_are_rejected() -> None:
    with pytest.raises(ConfigError, match=r"^component must be in \[0, 1\], got 2$"):
        TiltLearning(PARAMS, 2, 3)
    with pytest.raises(ConfigError, match=r"^lead_s must be in \[0, 1\], got -1$"):
        TiltLearning(PARAMS, 0, 3, -1.0)
