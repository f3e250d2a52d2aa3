"""The declaration of the tick's memory (wiping.control.layout): one place for every buffer, the
C calling convention generated from it, and the C code using only what it declares."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from wiping.control import layout

ROOT = Path(__file__).resolve().parents[1]
C_FILE = ROOT / "wiping" / "cell" / "_physics_loop.c"


def test_names_are_unique_and_kinds_and_owners_known() -> None:
    names = [b.name for b in layout.BUFFERS]
    assert len(names) == len(set(names))
    assert not set(names) & {*layout.FUNCTIONS, *layout.HANDLES}
    for b in layout.BUFFERS:
        assert b.kind in ("own", "field", "port"), b
        assert b.owner in ("impedance", "sensor", "loop", "mujoco", "setpoints"), b
        assert b.dtype in ("float64", "intp", "int32"), b
        assert (b.kind == "port") == (b.owner in ("mujoco", "setpoints")), b
    fields = [b.name for b in layout.BUFFERS if b.kind == "field"]
    assert fields == [name for name, _, _ in layout.REFERENCE]


def test_every_shape_is_a_size_of_the_declared_dimensions() -> None:
    dims = {"n": 7, "nv": 8, "steps": 4, "ns": 1, "nref": 0, "noise_rows": 1024}
    dims["nref"] = layout.reference_size(7, 8)
    assert dims["nref"] == 12 + 2 * (2 * 7 + 13) + 6 + 3 + 3 + 6 + 7 + 8 + 7 + 9 + 27
    for b in layout.BUFFERS:
        sizes = [layout.size(expr, dims) for expr in b.shape]
        assert all(s > 0 for s in sizes) or b.shape == ("-1",), b
    assert layout.size("2*n+1+12+n", dims) == 34
    with pytest.raises(ValueError, match=r"^bad size expression '__import__\(\"os\"\)'$"):
        layout.size('__import__("os")', dims)


def test_the_header_enumerates_the_declaration_in_order() -> None:
    header = layout.c_header()
    enums = re.findall(r"enum \{([^}]*)\}", header)
    assert len(enums) == 3
    names = [[s.strip() for s in e.replace("\n", " ").split(",") if s.strip()] for e in enums]
    assert names[0] == [f"A_{a.upper()}" for a in layout.addresses()] + ["N_ADDRESSES"]
    assert names[1] == [f"S_{s.upper()}" for s in layout.SIZES] + ["N_SIZES"]
    assert names[2] == [f"D_{d.upper()}" for d in layout.SCALARS] + ["N_SCALARS"]
    joined = "".join(re.findall(r'"([^"]*)"', header.split("#define LAYOUT", 1)[1]))
    assert joined == layout.layout()


def test_the_c_code_uses_only_declared_names() -> None:
    """Every A_*, S_* and D_* the C file reads is generated from the declaration: adding a
    buffer is one line of the declaration and its use."""
    header = layout.c_header()
    declared = set(re.findall(r"\b[ASD]_[A-Z0-9_]+\b", header))
    used = set(re.findall(r"\b[ASD]_[A-Z0-9_]+\b", C_FILE.read_text()))
    assert used <= declared, sorted(used - declared)
    assert '#include "_physics_loop_layout.h"' in C_FILE.read_text()


def test_setup_loads_the_declaration_without_the_package() -> None:
    """``setup.py`` loads the declaration by its path in a bare interpreter (no NumPy, no
    MuJoCo, no wiping importable) and generates the same header."""
    code = (
        "import importlib.util, sys\n"
        "sys.path = [p for p in sys.path if 'site-packages' not in p]\n"
        f"spec = importlib.util.spec_from_file_location('l', {str(layout.__file__)!r})\n"
        "m = importlib.util.module_from_spec(spec); sys.modules['l'] = m\n"
        "spec.loader.exec_module(m)\n"
        "assert 'numpy' not in sys.modules and 'wiping' not in sys.modules\n"
        "sys.stdout.write(m.c_header())\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert out.stdout == layout.c_header()
