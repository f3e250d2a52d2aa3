"""The README and the documentation pages say what is true: the README's commands are make
targets, its links and pictures exist and each picture names the command that made it; the
custom-law and Gymnasium examples of ``docs/usage.md`` are real code that runs."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from wiping.adaptation import AdaptationLaw, Observation

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
USAGE = ROOT / "docs" / "usage.md"
PAGES = sorted((ROOT / "docs").rglob("*.md"))


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", USAGE.read_text(), flags=re.S)


def _make_targets() -> set[str]:
    text = (ROOT / "Makefile").read_text()
    return set(re.findall(r"^([a-z][\w-]*):", text, flags=re.M))


def test_the_readme_is_a_front_door() -> None:
    """Short: the rest lives in the pages it links to."""
    assert 150 <= len(README.read_text().splitlines()) <= 200


@pytest.mark.parametrize(
    "path", [README, ROOT / "docs" / "getting-started.md"], ids=lambda p: p.name
)
def test_every_make_command_is_a_target(path: Path) -> None:
    named = set(re.findall(r"(?:`|^)make ([a-z][\w-]*)", path.read_text(), flags=re.M))
    assert {"demo", "test"} <= named
    assert named <= _make_targets(), named - _make_targets()


def test_the_readme_links_and_pictures_exist() -> None:
    text = README.read_text()
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert links
    missing = [link for link in links if "://" not in link and not (ROOT / link).exists()]
    assert not missing, missing


@pytest.mark.parametrize("path", [README, *PAGES], ids=lambda p: str(p.relative_to(ROOT)))
def test_every_picture_exists_and_the_readme_says_which_command_made_it(path: Path) -> None:
    text = path.read_text()
    pictures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert all((path.parent / p).exists() for p in pictures), pictures
    if path == README:
        assert pictures
        for p in pictures:
            caption = text[text.index(p) :].split("\n\n", 2)[1]
            assert re.search(r"`wiping (run|envelope|sweep) [^`]+`", caption), (p, caption)


def test_the_custom_law_example_runs() -> None:
    (code,) = [b for b in _blocks() if "class Proportional" in b]
    namespace: dict[str, object] = {}
    exec(compile(code, str(USAGE), "exec"), namespace)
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
    exec(compile(code, str(USAGE), "exec"), {})
    printed = float(capsys.readouterr().out)
    runner = run_method(load_scenario("tilted_compare", ["task.periods=2"]), "diff")
    assert printed == pytest.approx(runner.metrics["force_rms_per_period"][-1], rel=1e-5)


def test_the_readme_python_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    text = README.read_text()
    (code,) = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert '"task.periods=20"' in code
    exec(compile(code.replace('"task.periods=20"', '"task.periods=2"'), str(README), "exec"), {})
    status, last, hysteresis = capsys.readouterr().out.split()
    assert status == "ok" and float(last) > 0 and float(hysteresis) > 0


def test_the_scenario_keys_page_has_every_key_and_every_bundled_scenario() -> None:
    """The site's Scenario keys page (generated at build time by ``tools/docs_hooks.py``)."""
    import dataclasses
    import importlib.util
    import sys
    from typing import get_type_hints

    from wiping.config.scenario import Scenario

    spec = importlib.util.spec_from_file_location("wiping_docs_hooks", ROOT / "tools/docs_hooks.py")
    assert spec is not None and spec.loader is not None
    hooks = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = hooks
    spec.loader.exec_module(hooks)
    page = hooks.page()

    def keys(cls: type, prefix: str) -> list[str]:
        out = []
        hints = get_type_hints(cls)
        for f in dataclasses.fields(cls):
            out.append(prefix + f.name)
            sub = hooks.dataclass_of(hints[f.name])
            if sub is not None:
                out += keys(sub, prefix + f.name + ".")
        return out

    every = keys(Scenario, "")
    assert "dmp.afo.coupling" in every and "coaching.pushes.peak_n" in every
    assert not [k for k in every if f"| `{k}` |" not in page]
    assert all(f"| `{p.stem}` |" in page for p in (ROOT / "scenarios").glob("*.toml"))
    assert "| `task.period_s` | float | `2.0` | `[0.2, 20]` |" in page
