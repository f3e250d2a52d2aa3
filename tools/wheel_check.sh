#!/usr/bin/env bash
# Check the package as a user gets it: build the sdist and, from it, the wheel; install the wheel
# in a fresh virtual environment outside the checkout; run the command and a Panda-free subset of
# the tests against the installed package (`make wheel-check`, part of `make test`).
#
#   bash tools/wheel_check.sh [PYTHON]
#
# PYTHON (default .venv/bin/python) builds the package (`python -m build --no-isolation`: it needs
# the `dev` extra, which holds `build` and setuptools) and creates the fresh environment. The
# install takes the wheel's dependencies with the versions of constraints.txt from pip's
# configured index (or its cache). Everything happens in one temporary folder, removed at the
# end; the checkout is only read (the build's own wiping.egg-info aside).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
PY="${1:-$ROOT/.venv/bin/python}"
# the tests that run against the installed package: the data lookup, scenario loading (extends
# included), the scene builder and the robots (the Panda's tests skip without its extra), and the
# acceptance criteria of the default scenario, flat_acquire (Figs. 1-2: contact within two
# periods, 6 N held from period 5)
TESTS=(test_util_resources.py test_config_load.py test_config_scenario.py test_builder.py
  test_robots.py test_folders.py
  test_scenarios.py::test_flat_acquire_finds_contact_within_two_periods
  test_scenarios.py::test_flat_acquire_holds_6n_from_period_5)

WORK="$(mktemp -d "${TMPDIR:-/tmp}/wiping-wheel-check.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
case "$WORK/" in "$ROOT"/*)
  echo "wheel-check: error: the temporary folder $WORK is inside the checkout" >&2
  exit 1
  ;;
esac

say() { printf 'wheel-check: %s\n' "$*"; }
fail() {
  printf 'wheel-check: error: %s\n' "$*" >&2
  exit 1
}
START=$SECONDS
lap() { say "$1 ($((SECONDS - LAP)) s)"; LAP=$SECONDS; }
LAP=$SECONDS

# 1. the sdist, then the wheel built from the unpacked sdist (python -m build's default)
"$PY" -m build --no-isolation --outdir "$WORK/dist" "$ROOT" >"$WORK/build.log" 2>&1 \
  || { tail -n 30 "$WORK/build.log" >&2; fail "python -m build failed"; }
SDIST="$(ls "$WORK"/dist/wiping-*.tar.gz)"
WHEEL="$(ls "$WORK"/dist/wiping-*.whl)"
lap "built $(basename "$SDIST") and, from it, $(basename "$WHEEL")"

# 2. what the archives hold: every bundled file, the C source, what the build needs
"$PY" - "$ROOT" "$SDIST" "$WHEEL" <<'EOF'
import sys, tarfile, zipfile
from pathlib import Path

root, sdist, wheel = Path(sys.argv[1]), sys.argv[2], sys.argv[3]
data = {k: sorted(p.name for p in (root / k).glob(g)) for k, g in
        (("models", "*.xml"), ("scenarios", "*.toml"), ("envelopes", "*.toml"))}
with tarfile.open(sdist) as t:
    top = t.getnames()[0].split("/")[0]
    in_sdist = {n.removeprefix(top + "/") for n in t.getnames()}
with zipfile.ZipFile(wheel) as z:
    in_wheel = set(z.namelist())
need_sdist = {"setup.py", "pyproject.toml", "MANIFEST.in", "LICENSE", "README.md",
              "wiping/cell/_physics_loop.c", "wiping/cell/_linalg.c", "wiping/cell/_contact_patch.c",
              "wiping/control/layout.py"}
need_sdist |= {f"{k}/{n}" for k, names in data.items() for n in names}
need_wheel = {f"wiping/_data/{k}/{n}" for k, names in data.items() for n in names}
need_wheel |= {"wiping/py.typed", "wiping/cell/_physics_loop.pyi"}
missing = sorted(need_sdist - in_sdist) + sorted(need_wheel - in_wheel)
if not any(n.startswith("wiping/cell/_physics_loop.") and n.endswith((".so", ".pyd"))
           for n in in_wheel):
    missing.append("the compiled wiping/cell/_physics_loop extension")
if missing:
    sys.exit("wheel-check: error: missing from the archives: " + ", ".join(missing))
print(f"wheel-check: the sdist holds the {sum(map(len, data.values()))} data files, setup.py "
      "and the C source; the wheel holds the data and the compiled extension")
EOF
lap "archives checked"

# 3. a fresh environment outside the checkout, with the wheel (and pytest for the tests)
"$PY" -m venv "$WORK/venv"
V="$WORK/venv/bin"
"$V/python" -m pip install -q --disable-pip-version-check -c "$ROOT/constraints.txt" \
  "$WHEEL" pytest >"$WORK/install.log" 2>&1 \
  || { grep -v '^WARNING: Location' "$WORK/install.log" | tail -n 30 >&2; fail "pip install failed"; }
lap "installed the wheel in a fresh venv ($WORK/venv)"

# 4. the command, from a folder outside the checkout, against the installed package
mkdir "$WORK/cwd"
cd "$WORK/cwd"
unset PYTHONPATH WIPING_SCENARIOS WIPING_ENVELOPES
export MUJOCO_GL="${MUJOCO_GL:-egl}"
SITE="$("$V/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
FILE="$("$V/python" -c 'import wiping; print(wiping.__file__)')"
say "import wiping: $FILE"
case "$FILE" in "$SITE"/*) ;; *) fail "wiping is imported from $FILE, not from $SITE" ;; esac

VERSION="$(basename "$WHEEL" | cut -d- -f2)"
[ "$("$V/wiping" --version)" = "wiping $VERSION" ] || fail "wiping --version: $("$V/wiping" --version)"
say "wiping --version: wiping $VERSION"

LISTED="$("$V/wiping" list | cut -d' ' -f1 | sort | tr '\n' ' ')"
BUNDLED="$(cd "$ROOT/scenarios" && ls -- *.toml | sed 's/\.toml$//' | sort | tr '\n' ' ')"
[ "$LISTED" = "$BUNDLED" ] || fail "wiping list shows '$LISTED', the checkout has '$BUNDLED'"
say "wiping list: $(echo "$LISTED" | wc -w) scenarios, every bundled one"
lap "command checked"

# exit 0: every run of the scenario completed (1: one diverged; 2: bad input)
"$V/wiping" run flat_acquire --out "$WORK/out/flat_acquire" --quiet \
  || fail "wiping run flat_acquire exited $?"
"$V/python" - "$WORK/out/flat_acquire/metrics.json" <<'EOF' || fail "flat_acquire's metrics"
import json, sys

m = json.load(open(sys.argv[1]))
status = {name: run["status"] for name, run in m["runs"].items()}
assert m["scenario"] == "flat_acquire" and status and set(status.values()) == {"ok"}, status
print(f"wheel-check: wiping run flat_acquire: exit 0, runs {status}")
EOF
lap "ran flat_acquire"

# 5. a Panda-free subset of the tests, importing the installed package
WIPING_TEST_INSTALLED="$SITE" "$V/python" -m pytest -q -p no:cacheprovider \
  "${TESTS[@]/#/$ROOT/tests/}" || fail "the tests against the installed package failed"
lap "tests against the installed package passed"
say "all checks passed in $((SECONDS - START)) s"
