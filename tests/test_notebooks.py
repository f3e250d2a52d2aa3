"""Execute every notebook in ``notebooks/`` with the short run, ``WIPING_NOTEBOOK_PERIODS=3``.

Each notebook runs in a fresh ``python3`` kernel with ``notebooks/`` as its working directory (as
Jupyter and nbmake start it); a cell that raises fails the test. The kernel is this interpreter:
a ``python3`` kernel spec pointing at ``sys.executable`` is written to a temporary directory that
``JUPYTER_PATH`` puts first, so a user-level ``python3`` spec of another Python cannot be picked up.
Outputs go to a temporary directory (``WIPING_NOTEBOOK_OUT``), not into the repository.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
CELL_TIMEOUT_S = 600
SHORT_PERIODS = "3"


def _kernel_spec_dir(root: Path) -> Path:
    """A ``python3`` kernel spec running this interpreter's ipykernel, under ``root/kernels``."""
    spec = root / "kernels" / "python3"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(
        json.dumps(
            {
                "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                "display_name": "Python 3 (wiping tests)",
                "language": "python",
            }
        )
    )
    return root


def test_notebooks_exist() -> None:
    names = {p.name for p in NOTEBOOKS}
    assert {
        "01_quickstart.ipynb",
        "02_adaptation_methods.ipynb",
        "03_coaching.ipynb",
        "04_gym.ipynb",
    } <= names


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("ipykernel")
    if path.stem == "04_gym":
        pytest.importorskip("gymnasium", reason="04_gym needs the optional extra 'rl'")
    monkeypatch.setenv("JUPYTER_PATH", str(_kernel_spec_dir(tmp_path / "jupyter")))
    monkeypatch.setenv("WIPING_NOTEBOOK_PERIODS", SHORT_PERIODS)
    monkeypatch.setenv("WIPING_NOTEBOOK_OUT", str(tmp_path / "out"))
    monkeypatch.setenv("MUJOCO_GL", "egl")

    nb = nbformat.read(path, as_version=4)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    client = NotebookClient(
        nb,
        kernel_name="python3",
        timeout=CELL_TIMEOUT_S,
        resources={"metadata": {"path": str(NOTEBOOK_DIR)}},
    )
    try:
        client.execute()
    except CellExecutionError as exc:
        pytest.fail(f"{path.name}: a cell failed:\n{exc}", pytrace=False)

    code_cells = [c for c in nb.cells if c.cell_type == "code"]
    assert code_cells and all(c.get("execution_count") for c in code_cells)
    images = sum(
        "image/png" in out.get("data", {}) for c in code_cells for out in c.get("outputs", [])
    )
    assert images > 0, f"{path.name} displayed no figure"
