"""The agent's place in the loop: an adaptation law on the normal DOF whose output is the action.

The Gym environment acts on the DMP through the interface every law uses
(:class:`~wiping.adaptation.base.AdaptationLaw`), so the runner's loop needs no hook for it:
:class:`AgentLaw` takes the force law's place in :attr:`Parts.laws <wiping.runner.Parts.laws>`
(index 0, the DOF along the surface normal) and answers each tick with

* ``error``: the agent's external error for the DMP's weight update, eqs. (7)–(8) (the
  ``"error"`` action: the agent is an adaptation law in the paper's sense), and
* ``coupling``: the agent's acceleration coupling d inside eq. (1) (the ``"coupling"`` action;
  Direct's feedback term, eq. (15), is one such),

each added to what the scenario's force law answers when it is kept (``inner``), or alone when it
is switched off. The third action, an offset of the target along the force direction, is not a
law's output: the loop applies it (:attr:`ClosedLoop.target_offset
<wiping.runner.loop.ClosedLoop.target_offset>`).

Which DMP mode the normal DOF is in follows from that: with a kept law, the law's (it starts as in
a run); with none, ``"adapt"`` with a fresh covariance when the agent's error is what the DOF
learns from (``learns``), otherwise the DOF stays as the demonstration or batch fit left it
(``"repeat"``: the DMP keeps its z, and the agent's offset or coupling acts on top).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from wiping.adaptation.base import AdaptationLaw, LawStep, Mode, Observation
from wiping.errors import ConfigError

if TYPE_CHECKING:
    from wiping.dmp.primitive import PeriodicDMP


class AgentLaw(AdaptationLaw):
    """The agent on DMP DOF ``dof``, alone or added to the law ``inner`` (module docstring).

    Attributes:
        error: the agent's error for this tick (forcing units, as a law's ``LawStep.error``).
        coupling: the agent's coupling for this tick (forcing units, ``LawStep.coupling``).
    """

    mode: ClassVar[Mode] = "adapt"
    name: ClassVar[str] = "agent"

    def __init__(self, dof: int, inner: AdaptationLaw | None = None, learns: bool = False) -> None:
        super().__init__(dof)
        if inner is not None and inner.dof != self.dof:
            raise ConfigError(f"inner law acts on DOF {inner.dof}, the agent on {self.dof}")
        self.inner = inner
        self.learns = learns
        self.error = 0.0
        self.coupling = 0.0

    def start(self, dmp: PeriodicDMP) -> None:
        """The kept law starts as in a run; without one the DOF adapts from the agent's error
        (``learns``) or stays as it is."""
        if self.inner is not None:
            self.inner.start(dmp)
        elif self.learns:
            super().start(dmp)

    def step(self, obs: Observation) -> LawStep:
        """The inner law's answer plus the agent's error and coupling; without an inner law the
        logged signal is the force error F0 − F along ``obs.direction``."""
        if self.inner is None:
            return LawStep(
                error=self.error,
                coupling=self.coupling,
                signal=obs.force_ref - obs.normal_force(),
            )
        st = self.inner.step(obs)
        return LawStep(
            error=st.error + self.error,
            reference=st.reference,
            coupling=st.coupling + self.coupling,
            signal=st.signal,
        )
