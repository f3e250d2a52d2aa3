"""Force/torque sensing at the wrist: the contact wrench the environment exerts on the tool.

Raw reading
    MuJoCo's ``force``/``torque`` sensors at ``ft_site`` report, in the **site frame** S, the wrench
    ``(f_s, τ_s)`` that the flange (parent) applies to the tool subtree below the sensor (tool body,
    sponge, pad). The subtree has mass ``m`` and centre of mass ``c`` (site frame, sponge at rest).

Contact wrench (static balance of the subtree, inertia neglected)
    With ``g_S = Rᵀ g`` the gravity vector in the site frame (``R`` = site orientation,
    ``g`` = ``model.opt.gravity``), the subtree is in equilibrium under the sensor wrench, its
    weight and the contact wrench ``(f_c, τ_c)`` (about the site origin)::

        f_s + m g_S + f_c = 0              ⇒   f_c = −f_s − m g_S
        τ_s + c × m g_S + τ_c = 0          ⇒   τ_c = −τ_s − c × (m g_S)

    ``f_c`` is the force **the environment exerts on the tool** (pressing the pad down on a table
    with z up gives ``f_c,world ≈ (0, 0, +F_n)``; with the tool pointing down,
    ``f_c,site,z = −F_n``). In the world frame ``f_c,W = R f_c``. Pressing down with site z along
    the tool axis, the raw sensor reads ``f_s,z = F_n − m g`` (with the 0.45 kg tool, 10 N of
    contact reads ≈ 5.6 N), which this removes.

    ``weight_compensation = "none"`` skips the model-based terms (then :meth:`FTSensor.tare` at rest
    removes the weight at the current orientation only). :meth:`FTSensor.tare` in either mode stores
    the current filtered estimate as an offset that is subtracted from then on.

    The tool's inertia is not compensated: accelerating the tool (0.45 kg) at ``a`` adds ``−m a`` to
    the estimate (about 0.5 N at the turning points of a 0.5 Hz ±0.12 m stroke).

Noise and bias
    MuJoCo stores but does not apply the sensors' ``noise`` attribute, so noise is added here, to
    the raw reading in the site frame: ``f̃_s = f_s + b_f + n_f``, ``n_f ~ N(0, σ_f² I)`` (likewise
    torque), drawn from a seeded :class:`numpy.random.Generator`. A bias ``b_f`` in the reading
    therefore appears as ``−b_f`` in the contact-force estimate (site frame).

Low-pass filter
    Per channel, at the physics rate: first order or a second-order Butterworth
    (:mod:`wiping.control.lowpass`). Samples are recorded one per physics step and processed as a
    block (:meth:`FTSensor.record`, :meth:`FTSensor.process`), exactly the per-sample filter.

The buffers are the tick's workspace's (:mod:`wiping.control.layout`), so that the compiled tick
records and filters in the same memory. The ground truth of the contact is
:mod:`wiping.control.contact`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from wiping.control.gather import gather_index
from wiping.control.layout import NOISE_BATCH
from wiping.control.lowpass import block_matrices, lowpass_state_space, steady_state
from wiping.control.workspace import Dims, Workspace
from wiping.errors import ConfigError, ModelError
from wiping.util.validation import check_choice, check_int, check_range, check_vector

WEIGHT_MODES: tuple[str, ...] = ("model", "none")


@dataclass(frozen=True)
class SensorParams:
    """F/T sensor model; also the ``sensor`` section of a scenario.

    Attributes:
        noise_std_n: standard deviation of the force noise per axis, N, in [0, 10].
        bias_n: constant force bias added to the raw reading (sensor frame), N, each in
            [-10, 10]. It appears with the opposite sign in the contact-force estimate.
        filter_hz: low-pass cut-off frequency f_c, Hz, >= 0.01; it must lie below half the physics
            rate (checked where the rate is known: :class:`~wiping.cell.CellConfig` and the
            scenario).
        filter_order: 0 (no filter), 1 (first order) or 2 (second-order Butterworth).
        noise_std_nm: standard deviation of the torque noise per axis, N m, in [0, 10].
        bias_nm: constant torque bias added to the raw reading (sensor frame), N m, each in
            [-10, 10].
        weight_compensation: ``"model"`` (remove the tool's weight from its mass and centre of
            mass, rotated into the site frame) or ``"none"`` (use :meth:`FTSensor.tare` at rest).
    """

    noise_std_n: float = 0.2
    bias_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    filter_hz: float = 20.0
    filter_order: int = 1
    noise_std_nm: float = 0.0
    bias_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    weight_compensation: str = "model"

    def __post_init__(self) -> None:
        check_range("noise_std_n", self.noise_std_n, 0.0, 10.0)
        for b in check_vector("bias_n", self.bias_n, 3):
            check_range("bias_n", b, -10.0, 10.0)
        check_range("filter_hz", self.filter_hz, 0.01, math.inf, hi_open=True)
        check_int("filter_order", self.filter_order, 0, 2)
        check_range("noise_std_nm", self.noise_std_nm, 0.0, 10.0)
        for b in check_vector("bias_nm", self.bias_nm, 3):
            check_range("bias_nm", b, -10.0, 10.0)
        check_choice("weight_compensation", self.weight_compensation, WEIGHT_MODES)

    def equivalent_cutoff_hz(self) -> float | None:
        """The cut-off of the first-order filter with this filter's low-frequency group delay:
        ``filter_hz`` for order 1, ``filter_hz / √2`` for the Butterworth biquad (its delay is
        √2 / (2π f_c)), ``None`` without a filter."""
        if self.filter_order == 0:
            return None
        return self.filter_hz if self.filter_order == 1 else self.filter_hz / math.sqrt(2.0)


def check_filter_rate(filter_hz: float, physics_hz: float) -> None:
    """Raise :class:`~wiping.errors.ConfigError` unless ``filter_hz < physics_hz / 2``.

    The filter runs at the physics rate, so its cut-off must lie below that rate's Nyquist
    frequency. The message names the scenario keys (``sensor.filter_hz``, ``control.physics_hz``),
    which are also the field paths of :class:`~wiping.cell.CellConfig`.
    """
    nyquist = 0.5 * physics_hz
    if not filter_hz < nyquist:
        raise ConfigError(
            f"sensor.filter_hz must be < control.physics_hz / 2 ({nyquist:g} Hz), got {filter_hz:g}"
        )


def gravity_wrench_map(mass: float, com_site: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """``W`` (6 × 9) with ``W @ vec(R) = (−m g_S, −c × m g_S)``, ``g_S = Rᵀ g``.

    ``vec(R)`` is MuJoCo's row-major ``xmat`` of the site; ``g_S,i = Σ_j R_ji g_j``. Adding
    ``W vec(R)`` to ``−(f_s, τ_s)`` gives the contact wrench (module docstring).
    """
    G = np.zeros((3, 9))
    for i in range(3):
        for j in range(3):
            G[i, 3 * j + i] = gravity[j]
    cx, cy, cz = com_site
    skew = np.array([[0.0, -cz, cy], [cz, 0.0, -cx], [-cy, cx, 0.0]])
    return np.vstack([-mass * G, -mass * skew @ G])


# --------------------------------------------------------------------------------------------------
# The sensor


class FTSensor:
    """The wrist F/T sensor of one :class:`mujoco.MjData` (no global state).

    Per physics step call :meth:`record` (copies the raw reading and the site orientation into row
    ``i`` of a block), then :meth:`process` once for the block; :meth:`update` does both for one
    sample. Results: :attr:`force_site`, :meth:`force_world`, :attr:`torque_site` (filtered),
    :attr:`raw_force_site` (weight-compensated, noisy, unfiltered, last sample).

    ``workspace`` is the tick's memory, shared with the cell's impedance and loop (for blocks of
    its ``steps`` samples); ``None``: one of its own, which :meth:`resize` may resize.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        params: SensorParams,
        dt: float,
        rng: np.random.Generator,
        *,
        site: str = "ft_site",
        force_sensor: str = "ft_force",
        torque_sensor: str = "ft_torque",
        block: int = 1,
        workspace: Workspace | None = None,
    ) -> None:
        check_filter_rate(params.filter_hz, 1.0 / dt)
        self.params = params
        self.dt = float(dt)
        self._rng = rng
        try:
            self.site_id = model.site(site).id
            fadr = int(model.sensor_adr[model.sensor(force_sensor).id])
            tadr = int(model.sensor_adr[model.sensor(torque_sensor).id])
        except KeyError as exc:
            raise ModelError(f"model lacks the F/T sensor elements: {exc}") from exc
        self._W = self._weight_map(model, params)
        # Views into MjData (fixed buffers for the lifetime of ``data``).
        self._live = (
            data.sensordata[fadr : fadr + 3],
            data.sensordata[tadr : tadr + 3],
            data.site_xmat[self.site_id],
        )
        self._xmat_view = self._live[2]
        g = gather_index(data, self._live)
        self._gather = g
        self._take: Callable[..., np.ndarray] | None = None if g is None else g[0].take
        self._take_idx: np.ndarray = np.zeros(0, dtype=np.intp) if g is None else g[1]
        self._std = np.array([params.noise_std_n] * 3 + [params.noise_std_nm] * 3)
        self._bias = np.concatenate([params.bias_n, params.bias_nm]).astype(float)
        self._noisy = bool(np.any(self._std > 0.0))
        self._A, self._B, self._C, self._D = lowpass_state_space(
            params.filter_order, params.filter_hz, dt
        )
        self._init_buffers(model, block, workspace)
        self.resize(block)

    def _init_buffers(self, model: mujoco.MjModel, block: int, workspace: Workspace | None) -> None:
        """The sensor's buffers in the tick's workspace (one of its own when ``None``)."""
        g = self._gather
        ns = self._A.shape[0]
        if workspace is None:
            workspace = Workspace.private(Dims(model.nu, model.nv, block, ns))
        elif (workspace.dims.ns, workspace.dims.steps) != (ns, block):
            raise ConfigError(f"workspace must be for ns = {ns}, steps = {block}: {workspace.dims}")
        self.workspace = workspace
        if g is not None:
            workspace["index_rec"][...] = g[1]
            self._take_idx = workspace["index_rec"]
        # est = [f_s, τ_s, vec(R), 1] M_est, M_est = [−I; Wᵀ; −(bias + tare offset)] (16 × 6)
        self._M_est = workspace["mest"]
        self._M_est[:6] = -np.eye(6)
        self._M_est[6:15] = self._W.T
        self._neg_shift = self._M_est[15]
        self._filtered = self._A.shape[0] > 0
        self._offset = np.zeros(6)
        self._shift = np.zeros(6)
        self.wrench_site = workspace["wrench"]
        self.raw_wrench_site = workspace["raw"]
        self._xmat9 = workspace["xmat9"]
        self._xmat33 = self._xmat9.reshape(3, 3)
        self._force_view = self.wrench_site[:3]
        # The noise, drawn NOISE_BATCH samples at a time from the same generator: the same
        # numbers in the same order as one draw per sample.
        self._noise = workspace["noise"]
        self._noise_rows = [self._noise[k:] for k in range(NOISE_BATCH)]
        self._noise_next = NOISE_BATCH

    def _weight_map(self, model: mujoco.MjModel, params: SensorParams) -> np.ndarray:
        """The tool below the sensor (:attr:`mass`, :attr:`com_site`, at rest) and the map of
        its weight for ``weight_compensation = "model"`` (:func:`gravity_wrench_map`; zero for
        ``"none"``)."""
        body = int(model.site_bodyid[self.site_id])
        mujoco_data = mujoco.MjData(model)
        mujoco.mj_forward(model, mujoco_data)
        r = mujoco_data.site_xmat[self.site_id].reshape(3, 3)
        com_site = r.T @ (mujoco_data.subtree_com[body] - mujoco_data.site_xpos[self.site_id])
        self.mass = float(model.body_subtreemass[body])
        self.com_site = com_site
        if params.weight_compensation == "model":
            return gravity_wrench_map(self.mass, com_site, np.array(model.opt.gravity))
        return np.zeros((6, 9))

    # -- buffers -----------------------------------------------------------------------------

    def resize(self, block: int) -> None:
        """The recording buffers for blocks of up to ``block`` samples (and reset): the
        workspace's, anew for another ``block`` (a sensor's own workspace only)."""
        check_int("block", block, 1)
        if block > NOISE_BATCH:
            raise ValueError(f"block must be at most {NOISE_BATCH}, got {block}")
        self.block = block
        ns = self._A.shape[0]
        self._ns = ns
        ws = self.workspace
        fresh = ws.shared and block == ws.dims.steps
        # One row per sample: [f_s (3), τ_s (3), vec(R) (9), 1].
        self._rec = ws["rec"] if fresh else ws.reallocate("rec", block)
        self._rec[...] = 0.0
        self._rec[:, 15] = 1.0
        self._rec_in = [self._rec[i, :15] for i in range(block)]
        self._rec_parts = [(r[:3], r[3:6], r[6:15]) for r in self._rec_in]
        # Z = [filter state S (ns rows); estimates U (block rows)]: one product advances the filter.
        self._Z = ws["z"] if fresh else ws.reallocate("z", block)
        self._Z[...] = 0.0
        self._state = self._Z[:ns]
        self._out = ws["out"]
        self._block_cache: dict[int, tuple[np.ndarray, ...]] = {}
        if ws.dims.steps <= block:
            self._views(ws.dims.steps)  # the filter matrix of the tick's block, in the workspace
        self.reset()

    def _views(self, n: int) -> tuple[np.ndarray, ...]:
        """Buffers and the filter matrix of a block of ``n`` samples (cached).

        ``[S'; y_n] = [[Aⁿ, Γ], [O_n, T_n]] [S; U]`` (:func:`block_matrices`; only the last
        output row, the tick's measurement, is kept).
        """
        views = self._block_cache.get(n)
        if views is None:
            if not 1 <= n <= self.block:
                raise ValueError(f"block size must be in [1, {self.block}], got {n}")
            ns = self._ns
            O, T, An, Gam = block_matrices(self._A, self._B, self._C, self._D, n)
            big = np.block([[An, Gam], [O[-1:], T[-1:]]]) if ns else T[-1:]
            if n == self.workspace.dims.steps:  # the tick's block: the compiled tick's matrix too
                self.workspace["filter"][...] = big
                big = self.workspace["filter"]
            views = (
                self._rec[:n], self._Z[ns : ns + n], self._Z[: ns + n], self._Z[ns + n - 1],
                self._rec[n - 1, 6:15], big,
            )  # fmt: skip
            self._block_cache[n] = views
        return views

    def reset(self, wrench_site: np.ndarray | None = None) -> None:
        """Clear the tare offset and start the filter at rest on ``wrench_site`` (default zero)."""
        value = np.zeros(6) if wrench_site is None else np.asarray(wrench_site, dtype=float)
        self._offset[:] = 0.0
        self._shift[:] = self._bias
        np.negative(self._shift, out=self._neg_shift)
        self._state[:] = steady_state(self._A, self._B, value)
        self.wrench_site[:] = value
        self.raw_wrench_site[:] = value
        self._xmat9[:] = self._xmat_view

    # -- per-sample recording and block processing -------------------------------------------

    def record(self, i: int) -> None:
        """Copy the current raw reading and site orientation into row ``i`` of the block."""
        take = self._take
        if take is None:
            f, t, r = self._rec_parts[i]
            f[...], t[...], r[...] = self._live
        else:
            take(self._take_idx, out=self._rec_in[i], mode="clip")

    @property
    def gathered(self) -> bool:
        """Whether a sample is read in one gather by index
        (:func:`~wiping.control.gather.gather_index`; else array by array)."""
        return self._gather is not None

    def ports(self) -> dict[str, np.ndarray]:
        """The views of ``mjData`` a sample reads, by their names in
        :data:`wiping.control.layout.BUFFERS` (only when :attr:`gathered`)."""
        return {} if self._gather is None else {"span_rec": self._gather[0]}

    @property
    def filter_states(self) -> int:
        """The low-pass filter's number of states (0: unfiltered)."""
        ret: int = self._ns
        return ret

    @property
    def noisy(self) -> bool:
        """Whether samples get noise (:class:`SensorParams`' standard deviations)."""
        return self._noisy

    def noise_row(self, n: int) -> int:
        """The first row of :attr:`_noise` for the next ``n`` samples (drawing the next batch
        when this one has fewer rows left), and those rows taken; 0 without noise."""
        if not self._noisy:
            return 0
        k = self._noise_next
        if k + n > NOISE_BATCH:
            self._draw_noise()
            k = 0
        self._noise_next = k + n
        return k

    def process(self, n: int) -> None:
        """Turn the first ``n`` recorded samples into contact-wrench estimates and filter them:
        ``U = [f̃_s, τ̃_s, vec(R), 1] M_est − noise`` (module docstring), then the filter."""
        rec, est, Z, est_last, xmat_last, big = self._views(n)
        rec.dot(self._M_est, out=est)  # −(f_s, τ_s) − (m g_S, c × m g_S) − bias − tare offset
        if self._noisy:
            est -= self._noise_rows[self.noise_row(n)][:n]
        self.raw_wrench_site[...] = est_last
        self._xmat9[...] = xmat_last
        if self._filtered:
            out = self._out
            big.dot(Z, out=out)
            ns = self._ns
            self._state[...] = out[:ns]
            self.wrench_site[...] = out[ns]
        else:
            self.wrench_site[...] = est_last

    def _draw_noise(self) -> None:
        """The next NOISE_BATCH samples of noise, ``σ ∘ n``, ``n ~ N(0, I)``."""
        self._rng.standard_normal(out=self._noise)
        self._noise *= self._std

    def update(self) -> None:
        """Record and process one sample (the current state of ``data``)."""
        self.record(0)
        self.process(1)

    def tare(self) -> None:
        """Take the current filtered estimate as zero from now on (call at rest, out of contact)."""
        w = self.wrench_site.copy()
        self._offset += w
        self._shift += w
        np.negative(self._shift, out=self._neg_shift)
        self._state -= steady_state(self._A, self._B, w)
        self.wrench_site[:] = 0.0

    # -- results -----------------------------------------------------------------------------

    @property
    def force_site(self) -> np.ndarray:
        """Filtered contact force on the tool, site (tool) frame, N."""
        return self.wrench_site[:3]

    @property
    def torque_site(self) -> np.ndarray:
        """Filtered contact torque on the tool about the site origin, site frame, N m."""
        return self.wrench_site[3:]

    @property
    def raw_force_site(self) -> np.ndarray:
        """Unfiltered (noisy, weight-compensated) contact force, last sample, site frame, N."""
        return self.raw_wrench_site[:3]

    @property
    def xmat(self) -> np.ndarray:
        """Site orientation (3 × 3) at the last processed sample."""
        return self._xmat9.reshape(3, 3)

    def force_world(self) -> np.ndarray:
        """Filtered contact force on the tool, world frame, N (``R f_c``; a new array)."""
        ret: np.ndarray = self._xmat33.dot(self._force_view)
        return ret

    def force_world_into(self, out: np.ndarray) -> None:
        """:meth:`force_world` written into ``out`` (a contiguous float array of shape (3,))."""
        self._xmat33.dot(self._force_view, out=out)
