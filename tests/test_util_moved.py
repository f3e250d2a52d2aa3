"""The old module names of 0.1 (``wiping.util.moved``): they import, warn, and give the new
modules' names; the new modules keep their own identity."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from wiping.util.moved import MOVED, REMOVED_IN


def _fresh(code: str) -> subprocess.CompletedProcess[str]:
    """``code`` in a new interpreter (the old names are cached once imported)."""
    return subprocess.run(
        [sys.executable, "-W", "error::DeprecationWarning", "-c", code],
        capture_output=True,
        text=True,
        check=False,
    )


@pytest.mark.parametrize("old", sorted(MOVED))
def test_every_old_name_imports_with_a_warning_naming_the_new_place(old: str) -> None:
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning) as record:
        module = importlib.import_module(old)
    new_names = " and ".join(MOVED[old])
    assert (
        str(record[0].message) == f"{old} moved to {new_names}; the old name goes in {REMOVED_IN}"
    )
    for target in MOVED[old]:
        new = importlib.import_module(target)
        public = [k for k in vars(new) if not k.startswith("_")]
        assert all(hasattr(module, k) for k in public), (old, target)


def test_a_moved_module_is_the_same_object_and_keeps_its_spec() -> None:
    import wiping

    sys.modules.pop("wiping.figures", None)
    vars(wiping).pop("figures", None)  # set on the package by an earlier import of the old name
    with pytest.warns(DeprecationWarning):
        from wiping import figures  # the spelling of 0.1's notebooks
    import wiping.analysis.figures as new

    assert figures is new
    assert new.__spec__ is not None and new.__spec__.name == "wiping.analysis.figures"


def test_importing_wiping_itself_warns_nothing() -> None:
    out = _fresh("import wiping, wiping.app.experiment, wiping.analysis, wiping.cell")
    assert out.returncode == 0, out.stderr


def test_an_unknown_name_is_still_an_import_error() -> None:
    out = _fresh("import wiping.no_such_module")
    assert "ModuleNotFoundError: No module named 'wiping.no_such_module'" in out.stderr


def test_run_method_forwards_from_the_runner_and_is_public_at_the_top() -> None:
    import wiping
    import wiping.runner
    from wiping.app.experiment import run_method

    with pytest.warns(DeprecationWarning, match=r"^wiping\.runner\.run_method moved to "):
        assert wiping.runner.run_method is run_method
    assert wiping.run_method is run_method
