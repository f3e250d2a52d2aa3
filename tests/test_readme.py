"""The README's code: its custom-law and Gymnasium examples are real code that runs."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from wiping.adaptation import AdaptationLaw, Observation

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_custom_law_example_runs() -> None:
    (code,) = [b for b in _blocks() if "class Proportional" in b]
    namespace: dict[str, object] = {}
    exec(compile(code, str(README), "exec"), namespace)
    law = namespace["Proportional"](k=0.01)  # type: ignore[operator]
    assert isinstance(law, AdaptationLaw)
    obs = Observation(0.0, 0.004, 0.0, math.pi, np.array([0.0, 0.0, 5.0]), 6.0, np.zeros(3))
    step = law.step(obs)
    assert step.error == -0.01 and step.signal == 1.0


def test_the_gym_example_runs_the_diff_law_as_the_runner_does(
    capsys: pytest.CaptureFixture[str],
) -> None:
    pytest.importorskip("gymnasium", reason="needs the optional extra 'rl'")
    from wiping import load_scenario
    from wiping.app.experiment import run_method

    (code,) = [b for b in _blocks() if "wiping/Wiping-v0" in b]
    assert '"task.periods=20"' in code
    code = code.replace('"task.periods=20"', '"task.periods=2"')  # the same, shorter
    exec(compile(code, str(README), "exec"), {})
    printed = float(capsys.readouterr().out)
    runner = run_method(load_scenario("tilted_compare", ["task.periods=2"]), "diff")
    assert printed == pytest.approx(runner.metrics["force_rms_per_period"][-1], rel=1e-5)
