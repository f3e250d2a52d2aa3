"""The memory of one physics tick, declared once: every buffer the tick works on, by name.

A task tick's physics-rate part (the impedance reference, ``Λ`` and the nullspace terms, the
linearised law, the physics steps, the F/T samples and their filter) works on preallocated
buffers. This module declares them (:data:`BUFFERS`), in the manner of Drake's systems, where a
system declares its state and the memory lives in one context: :class:`~wiping.control.workspace.
Workspace` allocates each declared buffer once, the impedance
(:class:`~wiping.control.impedance.CartesianImpedance`) and the sensor
(:class:`~wiping.control.sensor.FTSensor`) compute in it, and the two ticks of
:mod:`wiping.cell.loop` — the Python reference and the compiled one — run on the same memory.

The same declaration is the compiled tick's calling convention: :func:`c_header` writes the C
enums of the addresses (:data:`FUNCTIONS`, :data:`HANDLES`, then the buffers in the order of
:data:`BUFFERS`), the sizes (:data:`SIZES`) and the scalars (:data:`SCALARS`) that
``wiping/cell/_physics_loop.c`` reads, and :func:`layout` the string by which a build of another
declaration is refused. ``setup.py`` loads this file by its path (it imports nothing but the
standard library) and generates the header at build time. Adding a buffer is one line here.

Each buffer has a shape of size expressions (:data:`DIMENSIONS`), an owner (who writes it:
``"impedance"``, ``"sensor"``, ``"loop"``; the loop's constants, such as the joints' ratings,
are filled once by the cell) and a kind: ``"own"`` (allocated by the workspace),
``"field"`` (a slice of the reference vector ``refv``, :data:`REFERENCE`) or ``"port"`` (memory
of MuJoCo's ``mjData`` or of the setpoints, bound by the loop, not allocated).
"""

from __future__ import annotations

from dataclasses import dataclass

NOISE_BATCH = 1024
"""Samples of sensor noise drawn at once (the largest block of samples a tick may record)."""

DIMENSIONS: tuple[tuple[str, str], ...] = (
    ("n", "the arm's joints (actuators)"),
    ("nv", "the model's degrees of freedom (the arm's first, then the sponge)"),
    ("steps", "physics steps per task tick"),
    ("ns", "the F/T low-pass filter's states (its order)"),
    ("nref", "the entries of the reference vector refv (the sum of REFERENCE)"),
    ("noise_rows", "NOISE_BATCH"),
)
"""The names a shape may use, with what they count."""


@dataclass(frozen=True)
class Buffer:
    """One declared buffer (module docstring).

    Attributes:
        name: its name (the C code's ``A_<NAME>``).
        shape: its shape, each entry a size expression of :data:`DIMENSIONS` (``"2*n+1"``).
        owner: who writes it: ``"impedance"``, ``"sensor"``, ``"loop"`` or, for a port,
            ``"mujoco"`` or ``"setpoints"``.
        kind: ``"own"``, ``"field"`` or ``"port"``.
        dtype: ``"float64"``, ``"intp"`` (an index) or ``"int32"``.
        doc: what it holds.
    """

    name: str
    shape: tuple[str, ...]
    owner: str
    kind: str = "own"
    dtype: str = "float64"
    doc: str = ""


def _own(name: str, shape: tuple[str, ...], owner: str, doc: str, dtype: str = "float64") -> Buffer:
    return Buffer(name, shape, owner, "own", dtype, doc)


def _port(
    name: str, shape: tuple[str, ...], owner: str, doc: str, dtype: str = "float64"
) -> Buffer:
    return Buffer(name, shape, owner, "port", dtype, doc)


REFERENCE: tuple[tuple[str, str, str], ...] = (
    ("ev2", "12", "[e(q0) (6); −ẋ_ref (6)] of the linearised law"),
    ("uext", "2*(2*n+13)", "[W | U_J̇ | U_J] (2 × (2n + 13)): [c0; c1] = Uext [Gᵀ; J̇; J]"),
    ("kdx6", "6", "[K Δx; 0]"),
    ("x_ref", "3", "the setpoint position of the tick's start"),
    ("dx", "3", "Δx, the setpoint's step per physics step"),
    ("xd_ref", "6", "the twist ẋ_ref the damping tracks"),
    ("qd_ref", "n", "q̇_ref of the posture term"),
    ("qdd", "nv", "q̈_ref (the sponge's entry stays 0)"),
    ("bqd", "n", "B q̇_ref, the joints' passive damping at the reference velocity"),
    ("r_ref", "9", "R_ref, row-major"),
    ("mrot", "27", "the orientation error map of R_ref (3 × 9)"),
)
"""The reference vector ``refv``: the setpoint quantities of a tick, in this order, so that one
sparse linear map of the two setpoints writes them all (``CartesianImpedance.set_tick``)."""

BUFFERS: tuple[Buffer, ...] = (
    # the impedance: linearize and compute_linearized
    _own("jdj", ("12", "nv"), "impedance", "[J̇; J] of the TCP site as MuJoCo writes it"),
    _own("big", ("2*n+1+12+n", "n"), "impedance", "the stack [Gᵀ; J̇; J; I] (arm columns)"),
    _own("qn", ("2*n", "6+n"), "impedance", "[Qᵀ | NGsT] with Q = [−K J, −D J]"),
    _own("coef", ("12", "2"), "impedance", "[0, −h D; −K, −D]"),
    _own("g", ("6", "12"), "impedance", "[diag K, −diag D]"),
    _own("f", ("6",), "impedance", "F0, the wrench of the tick's first state"),
    _own("pt", ("3*n+2", "n"), "impedance", "Pᵀ = [Aᵀ; Bᵀ; I; c0ᵀ; c1ᵀ], the tick's law"),
    _own("rows", ("steps", "3*n+2"), "impedance", "one input row [q; q̇; b; 1; i] per step"),
    _own("index_law", ("3*n",), "impedance", "where (q, q̇, qfrc_bias) sit in span_law", "intp"),
    # the impedance: update_dynamics
    _own("x_minv", ("6", "nv"), "impedance", "J M⁻¹"),
    _own("a6", ("6", "6"), "impedance", "J M⁻¹ Jᵀ + λ I"),
    _own("lam", ("6", "6"), "impedance", "Λ, the task-space inertia"),
    _own("d_scale", ("6",), "impedance", "2 ζ √K: D = this · √Λ_ii"),
    _own("d6", ("6",), "impedance", "D, the task-space damping"),
    _own("y", ("6", "nv"), "impedance", "Λ J M⁻¹"),
    _own("n_t", ("n", "n"), "impedance", "Nᵀ, the nullspace projector (arm block)"),
    _own("mfull", ("nv", "nv"), "impedance", "M (its diagonal is what the loop writes)"),
    _own("kndn", ("2", "n", "1"), "impedance", "[K_n; −D_n] as columns"),
    # the impedance: set_tick
    _own("refv", ("nref",), "impedance", "the reference vector (REFERENCE)"),
    *(Buffer(name, (size,), "impedance", "field", "float64", doc) for name, size, doc in REFERENCE),
    _own("mqdd", ("nv",), "impedance", "M q̈_ref"),
    _own("tick_index", ("2", "nref"), "loop", "set_tick's map: the two entries read", "intp"),
    _own("tick_coef", ("2", "nref"), "loop", "set_tick's map: their coefficients"),
    # the sensor: record and process
    _own("rec", ("steps", "16"), "sensor", "one sample [f_s; τ_s; vec(R); 1] per step"),
    _own("index_rec", ("15",), "sensor", "where (f_s, τ_s, R) sit in span_rec", "intp"),
    _own("mest", ("16", "6"), "sensor", "M_est: a sample's row times it is its estimate"),
    _own("z", ("ns+steps", "6"), "sensor", "[filter state; the tick's estimates]"),
    _own("noise", ("noise_rows", "6"), "sensor", "a batch of the noise, σ ∘ N(0, I)"),
    _own("filter", ("ns+1", "ns+steps"), "sensor", "[[Aⁿ, Γ], [O_n, T_n]] of a tick's block"),
    _own("out", ("ns+1", "6"), "sensor", "the filter's new state and output"),
    _own("raw", ("6",), "sensor", "the last sample's estimate, unfiltered"),
    _own("xmat9", ("9",), "sensor", "the F/T site's orientation at the last sample"),
    _own("wrench", ("6",), "sensor", "the filtered estimate"),
    # the loop: the joint-speed and torque watch of every physics step (wiping.cell.monitor)
    _own("watch", ("steps", "3"), "loop", "per step [max_i |q̇_i| / q̇max_i; that i; saturated]"),
    _own("qd_max_inv", ("n",), "loop", "1 / q̇max_i, the arm's rated speeds (the cell's)"),
    _own("ctrl_range", ("n", "2"), "loop", "[lo, hi] of each ctrl (±inf: not ctrllimited)"),
    # ports: memory of mjData and of the setpoints, bound by the loop
    _port("xmat", ("9",), "mujoco", "the TCP site's orientation (data.site_xmat row)"),
    _port("xpos", ("3",), "mujoco", "the TCP site's position (data.site_xpos row)"),
    _port("ctrl", ("n",), "mujoco", "data.ctrl"),
    _port("span_law", ("-1",), "mujoco", "the span of mjData that holds q, q̇ and qfrc_bias"),
    _port("span_rec", ("-1",), "mujoco", "the span of mjData that holds the F/T reading"),
    _port("qvel", ("nv",), "mujoco", "data.qvel"),
    _port("warnings", ("-1",), "mujoco", "data.warning.number (a strided view)", "int32"),
    _port("stacked", ("-1",), "setpoints", "[previous; latest] setpoint, one vector"),
)
"""Every buffer of a physics tick, in the order the compiled tick is handed them."""

FUNCTIONS: tuple[str, ...] = (
    "mj_step1", "mj_step2", "mj_jacSite", "mj_jacDot", "mj_solveM", "mj_mulM", "mj_kinematics",
    "mj_comPos", "mj_comVel",
)  # fmt: skip
"""The MuJoCo functions the compiled tick calls (signatures unchanged through MuJoCo 3 and 4)."""
HANDLES: tuple[str, ...] = ("mju_user_error", "model", "data")
"""MuJoCo's legacy error-handler slot, and the ``mjModel`` and ``mjData`` of the cell."""
SIZES: tuple[str, ...] = (
    "n", "nv", "site", "body", "steps", "n_in", "n_rec", "ns", "noisy", "noise_rows", "nwarning",
    "warning_stride", "nref", "feedforward",
)  # fmt: skip
"""The integers the compiled tick is handed, in order."""
SCALARS: tuple[str, ...] = ("h", "force_limit_sq", "reg", "dn_scale")
"""Its floats, in order: the physics step, the squared force limit, λ and −2 ζ_n √K_n."""


def addresses() -> tuple[str, ...]:
    """The names of what the compiled tick is handed by address, in its order."""
    return (*FUNCTIONS, *HANDLES, *(b.name for b in BUFFERS))


def layout() -> str:
    """:func:`addresses`, :data:`SIZES` and :data:`SCALARS` as one string: a built extension
    whose ``LAYOUT`` differs was built from another declaration and is not used."""
    return ";".join(",".join(names) for names in (addresses(), SIZES, SCALARS))


def reference_size(n: int, nv: int) -> int:
    """``nref``, the length of the reference vector for ``n`` joints and ``nv`` dofs."""
    return sum(size(expr, {"n": n, "nv": nv}) for _, expr, _ in REFERENCE)


def size(expr: str, dims: dict[str, int]) -> int:
    """The value of a size expression (sums and products of :data:`DIMENSIONS` and integers)."""
    allowed = set("0123456789+-*() _") | set("".join(dims))
    if not set(expr) <= allowed:
        raise ValueError(f"bad size expression {expr!r}")
    return int(eval(expr, {"__builtins__": {}}, dict(dims)))


def _enum(prefix: str, names: tuple[str, ...], total: str) -> str:
    items = [f"{prefix}_{name.upper()}" for name in names]
    lines, line = [], "   "
    for item in [*items, total]:
        if len(line) + len(item) + 2 > 99:
            lines.append(line.rstrip())
            line = "   "
        line += f" {item},"
    lines.append(line.rstrip().rstrip(","))
    return "enum {\n" + "\n".join(lines) + "\n};\n"


def c_header() -> str:
    """The C header of the compiled tick's calling convention (module docstring)."""
    text = layout()
    chunks = [text[i : i + 90] for i in range(0, len(text), 90)]
    return (
        "/* Generated from wiping/control/layout.py (setup.py): do not edit. */\n"
        + _enum("A", addresses(), "N_ADDRESSES")
        + _enum("S", SIZES, "N_SIZES")
        + _enum("D", SCALARS, "N_SCALARS")
        + "#define LAYOUT \\\n"
        + " \\\n".join(f'    "{c}"' for c in chunks)
        + "\n"
    )
