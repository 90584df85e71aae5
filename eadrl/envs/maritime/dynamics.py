"""All vessels of a scene in one array: the model of :mod:`eadrl.envs.maritime.vessel` integrated with RK4.

Each vessel has its own :class:`~eadrl.envs.maritime.vessel.VesselModel` (e.g. scaled from its AIS length and beam), its
own autopilot gains, and all share the drift (current, leeway) of :mod:`eadrl.envs.maritime.drift`.

Implementation: the kinematics is made polynomial by carrying ``cos(psi)`` and ``sin(psi)`` as two extra states
(``d cos/dt = -r sin``, ``d sin/dt = r cos``), set from the heading by :meth:`FleetDynamics.reset`, at the start of every
:meth:`FleetDynamics.advance` call and in the pure :meth:`FleetDynamics.rk4_step`, and integrated in between (their
RK4 error is of the same order as that of the other states). The working array of a fleet is component-major,
``(13, N)`` (one row per quantity, one column per vessel, so that every slice used in the inner loop is contiguous)::

    x_m, y_m, heading_rad, surge_m_s, sway_m_s, yaw_rate_rad_s, 1, rudder_rad, thrust_n, cos(heading), sin(heading),
    drift_north_m_s, drift_east_m_s

The whole right-hand side is then linear in the working array ``x`` and sixteen features ``p`` of it: fifteen products
of two rows, ``u cos, v sin, u sin, v cos, r sin, r cos, v r, r r, u r, u v`` (kinematics, Coriolis), ``|u| u, |u| v,
|u| r`` (speed damping), ``delta T, delta u`` (rudder), and the cubic ``(delta u) u``: ``x_dot = A^T [x; p]``
(:func:`_quadratic_form`, one A per model). Thrust, rudder and drift have zero derivative, which is the zero-order
hold of the actuators over a step and of the drift over an ``advance`` call.

One RK4 step works on one buffer (:class:`_Rk4Buffer`) that holds the features ``p_1 ... p_4`` of the four stages and
``x``. Every stage state is linear in what the buffer holds so far, and so is the result ``x + (k1 + 2 k2 + 2 k3 + k4)
/ 6``; so each stage is one product of a constant matrix with the buffer, which gives the two row selections whose
elementwise product is the next ``p`` (then ``|u|`` for three left factors and one more product for the cubic,
:func:`_rk4_matrices`). The final product also returns what the next sub-step needs: the autopilot signal (the set-point
and integrator offsets, kept as constant rows of the buffer, plus the feedback terms: the read-out protocol of
:mod:`eadrl.envs.maritime.autopilot`), the rate-limit bounds ``actuators -/+ rate * step`` and the row selections for
the first stage (its actuator factors are refreshed after the autopilot has moved the actuators). When all vessels
share one model and one set of gains the matrices are shared (2-D products); otherwise each vessel has its own and the
products are batched over the vessels, on the same component-major arrays.

With ``compiled=True`` the sub-step loop runs instead as one numba kernel over the vessels
(:func:`eadrl.envs.maritime.compiled.advance_fleets`: the same model, right-hand side ``A^T [x; p]`` summed term by
term), which agrees with the fused products up to rounding (:mod:`eadrl.envs.maritime.compiled`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Hashable, Sequence
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eadrl.envs.maritime import compiled as kernels
from eadrl.envs.maritime.autopilot import AutopilotGains, HeadingSpeedAutopilot
from eadrl.envs.maritime.drift import Drift
from eadrl.envs.maritime.geometry import wrap_angle_rad
from eadrl.envs.maritime.vessel import STATE_FIELDS, VesselModel, check_state, check_step, check_vector

# Rows of the (13, N) working array (see the module docstring).
_N_STATE = len(STATE_FIELDS)
_SURGE, _SWAY, _YAW_RATE, _ONE, _RUDDER, _THRUST, _COS, _SIN, _DRIFT_NORTH, _DRIFT_EAST = range(3, 13)
_N_WORK = 13
_ACTUATORS = slice(_RUDDER, _THRUST + 1)  # [rudder, thrust], the channel order of the autopilot
_TRIG = slice(_COS, _SIN + 1)
_DRIFT = slice(_DRIFT_NORTH, _DRIFT_EAST + 1)
_AUTOPILOT_INPUTS = slice(2, 6)  # [heading, surge, sway, yaw rate], what the autopilot reads
_TRIG_PHASE_RAD = np.array([[0.0], [0.5 * np.pi]])  # cos(psi - [0, pi/2]) = [cos psi, sin psi]
# The features p: products of two rows (left, right), then the cubic (delta u) u.
_U_COS, _V_SIN, _U_SIN, _V_COS, _R_SIN, _R_COS, _VR, _RR, _UR, _UV, _AU_U, _AU_V, _AU_R, _DT, _DU, _DUU = range(16)
_PRODUCTS = (
    (_SURGE, _COS),
    (_SWAY, _SIN),
    (_SURGE, _SIN),
    (_SWAY, _COS),
    (_YAW_RATE, _SIN),
    (_YAW_RATE, _COS),
    (_SWAY, _YAW_RATE),
    (_YAW_RATE, _YAW_RATE),
    (_SURGE, _YAW_RATE),
    (_SURGE, _SWAY),
    (_SURGE, _SURGE),  # left factor made |u|
    (_SURGE, _SWAY),  # left factor made |u|
    (_SURGE, _YAW_RATE),  # left factor made |u|
    (_RUDDER, _THRUST),
    (_RUDDER, _SURGE),
)
_N_PAIRS = len(_PRODUCTS)
_N_FEATURES = _N_PAIRS + 1
_ABS_LEFT = slice(_AU_U, _AU_R + 1)  # pairs whose left factor is |u|
_RUDDER_PAIRS = slice(_DT, _DU + 1)  # pairs whose left factor is the rudder angle
_SELECT = np.vstack([np.eye(_N_WORK)[[pair[side] for pair in _PRODUCTS]] for side in (0, 1)])  # (30, 13)
# Rows of an RK4 buffer (:class:`_Rk4Buffer`): the features of stages 4, 3, 2, 1, m constant rows (offsets of the
# read-outs), the working array at the start of the step, its k read-outs, then the two row selections (left, right)
# whose products are the first stage's features.
_N_STAGES = 4
_FEATURES_END = _N_STAGES * _N_FEATURES
_N_SIGNAL = 4  # rows of the autopilot signal
_FLUSH_TO_ZERO = 1e-150  # sway [m/s] and yaw rate [rad/s] below this are set to 0 after each advance
_Key = TypeVar("_Key", bound=Hashable)


@functools.lru_cache(maxsize=64)
def _quadratic_form(model: VesselModel) -> NDArray[np.float64]:
    """Matrix A (29, 13) with ``x_dot = A^T [x; p]`` for the working array x and its features p (module docstring),
    cached per model object (models are immutable; a fleet built at every reset reuses it).

    :param model: vessel model
    :return: A (read-only)
    """
    feature = _N_WORK + np.arange(_N_FEATURES)
    m11, m22, m23 = model.coriolis_coefficients
    mass_inv = np.linalg.inv(model.mass_matrix)
    # tau_rudder = [0, Y_R, x_R Y_R] with Y_R = -c_R delta U_R^2, U_R^2 = k_u u^2 + k_T T.
    rudder = mass_inv @ np.array([0.0, -1.0, -model.rudder_x_m]) * model.rudder_lift_coefficient_kg_m
    # C(nu) nu = [-m22 v r - m23 r^2, m11 u r, (m22 - m11) u v + m23 u r]; its contribution to nu_dot is -M^-1 C(nu) nu.
    coriolis = {
        _VR: np.array([-m22, 0.0, 0.0]),
        _RR: np.array([-m23, 0.0, 0.0]),
        _UR: np.array([0.0, m11, m23]),
        _UV: np.array([0.0, 0.0, m22 - m11]),
    }
    form = np.zeros((_N_WORK + _N_FEATURES, _N_WORK))
    form[feature[_U_COS], 0], form[feature[_V_SIN], 0], form[_DRIFT_NORTH, 0] = 1.0, -1.0, 1.0  # u cos - v sin + c_N
    form[feature[_U_SIN], 1], form[feature[_V_COS], 1], form[_DRIFT_EAST, 1] = 1.0, 1.0, 1.0  # u sin + v cos + c_E
    form[_YAW_RATE, 2] = 1.0  # heading_dot = r
    nu_dot = slice(_SURGE, _YAW_RATE + 1)
    form[_THRUST, nu_dot] = mass_inv[:, 0]
    for column, (state, speed_feature) in enumerate(((_SURGE, _AU_U), (_SWAY, _AU_V), (_YAW_RATE, _AU_R))):
        form[state, nu_dot] = -mass_inv @ model.damping_matrix[:, column]
        form[feature[speed_feature], nu_dot] = -mass_inv @ model.speed_damping_matrix[:, column]
    for index, coefficient in coriolis.items():
        form[feature[index], nu_dot] = -mass_inv @ coefficient
    form[feature[_DT], nu_dot] = rudder * model.slipstream_coefficient_m2_s2_n
    form[feature[_DUU], nu_dot] = rudder * model.rudder_inflow_factor
    form[feature[_R_SIN], _COS] = -1.0  # d cos(psi)/dt = -r sin(psi)
    form[feature[_R_COS], _SIN] = 1.0  # d sin(psi)/dt = r cos(psi)
    form.flags.writeable = False
    return form


def _rk4_matrices(form: NDArray[np.float64], dt_s: float, readout: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Constant matrices of one fused RK4 step on an :class:`_Rk4Buffer` with m offset rows (module docstring).

    With the buffer vector ``b = [p_4; p_3; p_2; p_1; o; x]`` (o: the offsets), each stage state is ``T_s b`` and its
    derivative ``d_s b = A^T [T_s b; p_s]``, with ``T_1 b = x``, ``T_2 = T_1 + dt/2 d_1``, ``T_3 = T_1 + dt/2 d_2``,
    ``T_4 = T_1 + dt d_3``; the result is ``x' = (T_1 + dt/6 (d_1 + 2 d_2 + 2 d_3 + d_4)) b``.

    :param form: A from :func:`_quadratic_form`
    :param dt_s: step [s]
    :param readout: (k, m + 13) affine read-outs ``R [o; x]`` to return with a working array
    :return: ``start`` (k + 30, m + 13): the read-outs and row selections of ``[o; x]``; ``to_stage_2 ...
        to_stage_4`` (30, 16 s + m + 13) for s = 1, 2, 3: the row selections of the next stage state from the buffer
        rows ``[p_s, ..., p_1, o, x]``; ``to_end`` (13 + k + 30, 64 + m + 13): ``x'``, its read-outs and row
        selections from all buffer rows
    """
    n_offsets = readout.shape[1] - _N_WORK
    work_start = _FEATURES_END + n_offsets
    identity = np.eye(work_start + _N_WORK)
    take = identity[work_start:]  # T_1: the working array

    def derivative(stage: NDArray[np.float64], s: int) -> NDArray[np.float64]:
        start = (_N_STAGES - s) * _N_FEATURES  # rows of p_s in the buffer
        return form[:_N_WORK].T @ stage + form[_N_WORK:].T @ identity[start : start + _N_FEATURES]

    slopes = []
    stage = take
    to_stage = []
    for s, factor in enumerate((0.5, 0.5, 1.0), 1):
        slopes.append(derivative(stage, s))
        stage = take + (factor * dt_s) * slopes[-1]
        to_stage.append(_SELECT @ stage[:, (_N_STAGES - s) * _N_FEATURES :])  # the columns of p_(s+1) ... p_4 are 0
    slopes.append(derivative(stage, _N_STAGES))
    end = take + (dt_s / 6.0) * (slopes[0] + 2.0 * slopes[1] + 2.0 * slopes[2] + slopes[3])
    offsets = identity[_FEATURES_END:work_start]
    start = np.vstack((readout, np.hstack((np.zeros((2 * _N_PAIRS, n_offsets)), _SELECT))))
    to_end = np.vstack((end, readout[:, :n_offsets] @ offsets + readout[:, n_offsets:] @ end, _SELECT @ end))
    return (start, *to_stage, to_end)


def _fleet_matrices(
    keys: Sequence[_Key], build: dict[_Key, tuple[NDArray[np.float64], ...]]
) -> tuple[tuple[NDArray[np.float64], ...], bool]:
    """The matrices of every vessel: shared (2-D) when all vessels have one key, else stacked per vessel (3-D).

    :param keys: one key per vessel
    :param build: matrices per distinct key
    :return: (matrices, batched)
    """
    if len(build) == 1:
        return next(iter(build.values())), False
    return tuple(np.stack([build[key][j] for key in keys]) for j in range(len(next(iter(build.values()))))), True


class _Rk4Buffer:
    """Work space of the fused RK4 step; rows ``[p_4, p_3, p_2, p_1, offsets, x, read-outs, left, right]``.

    One column per vessel. All slices used by :meth:`step` are made once here (view creation costs about as much as
    a small ufunc call), as the operands of the matrix products: the views themselves, or, for per-vessel (batched)
    matrices, their (N, rows, 1) transposes. With ``n_scenes`` the buffer is a stack of one such buffer per scene,
    (n_scenes, rows, N), and each product is one ``np.matmul`` over the scenes of shared 2-D matrices: per scene the
    same BLAS product, of the same (rows, N) operands, as an unstacked buffer's ``np.dot``.

    :param n: number of vessels (per scene)
    :param n_offsets: rows of offsets of the read-outs (before the working array)
    :param n_readouts: rows of read-outs (after the working array)
    :param batched: whether the matrices are per vessel
    :param n_scenes: number of stacked scenes (shared matrices only), None for an unstacked buffer
    """

    def __init__(self, n: int, n_offsets: int, n_readouts: int, batched: bool, n_scenes: int | None = None) -> None:
        if batched and n_scenes is not None:
            raise ValueError("a stack of scenes needs matrices shared by all vessels")

        def operand(view: NDArray[np.float64]) -> NDArray[np.float64]:
            return view.T[..., None] if batched else view

        #: the matrix product: ``np.dot`` for shared 2-D matrices (less call overhead than ``np.matmul`` at this size),
        #: ``np.matmul`` batched over the vessels or the scenes otherwise
        self.product = np.matmul if batched or n_scenes is not None else np.dot

        work_start = _FEATURES_END + n_offsets
        work_end = work_start + _N_WORK
        scenes = () if n_scenes is None else (n_scenes,)
        self.array = np.zeros((*scenes, work_end + n_readouts + 2 * _N_PAIRS, n))

        def rows(start: int | None, stop: int | None = None) -> NDArray[np.float64]:
            return self.array[..., start:stop, :]

        self.offsets = rows(_FEATURES_END, work_start)
        self.work = rows(work_start, work_end)
        self.work[..., _ONE, :] = 1.0
        self.heading = self.work[..., 2, :]
        self.heading_row = self.work[..., 2:3, :]  # the heading as a (..., 1, N) row, for _sync_trig
        self.trig = self.work[..., _TRIG, :]
        self.decaying = self.work[..., _SWAY : _YAW_RATE + 1, :]  # sway and yaw rate, flushed to zero after advancing
        self.actuators = self.work[..., _ACTUATORS, :]
        self.actuator_rows = (self.actuators[..., :1, :], self.actuators[..., 1:, :])  # [rudder], [thrust]
        self.readouts = rows(work_end, work_end + n_readouts)
        #: operands of the ``start`` product: the offsets and the working array in, the read-outs and selections out
        self.start_operands = (operand(rows(_FEATURES_END, work_end)), operand(rows(work_end)))
        #: where the previous step writes its result: the working array, its read-outs and row selections
        self.outputs = operand(rows(work_start))
        starts = [(_N_STAGES - s) * _N_FEATURES for s in range(1, _N_STAGES + 1)]  # of p_1 ... p_4
        self.features = tuple(rows(i, i + _N_FEATURES) for i in starts)
        self.inputs = tuple(operand(rows(i, work_end)) for i in starts)  # [p_s, ..., p_1, offsets, x]
        first = rows(work_end + n_readouts)
        self.stage = np.empty((*scenes, 2 * _N_PAIRS, n))  # row selections of the current stage state
        self.stage_operand = operand(self.stage)
        #: the first stage's actuator factors: the rudder angle twice (left), the thrust once (right)
        self.first_actuators = (first[..., _RUDDER_PAIRS, :], first[..., _N_PAIRS + _DT : _N_PAIRS + _DT + 1, :])
        #: per stage: the |u| left factors, the left and right factors, the products, the delta u product and its
        #: right factor u, and the cubic feature (stage 1 from the first selections, later ones from the scratch)
        self.stages = tuple(
            (
                selections[..., _ABS_LEFT, :],
                selections[..., :_N_PAIRS, :],
                selections[..., _N_PAIRS:, :],
                features[..., :_N_PAIRS, :],
                features[..., _DU : _DU + 1, :],
                selections[..., _N_PAIRS + _DU : _N_PAIRS + _DU + 1, :],
                features[..., _DUU : _DUU + 1, :],
            )
            for selections, features in zip((first, self.stage, self.stage, self.stage), self.features, strict=True)
        )

    def step(self, matrices: tuple[NDArray[np.float64], ...], out: NDArray[np.float64]) -> None:
        """One RK4 step of :attr:`work` (its read-outs and row selections must be set); cos/sin are integrated.

        :param matrices: from :func:`_rk4_matrices` (2-D, or stacked per vessel)
        :param out: operand that receives the working array after the step, its read-outs and row selections (another
            buffer's :attr:`outputs`)
        """
        _, to_stage_2, to_stage_3, to_stage_4, to_end = matrices
        x1, x2, x3, x4 = self.inputs
        stage, product = self.stage_operand, self.product
        (
            (a1, l1, r1, p1, d1, u1, c1),
            (a2, l2, r2, p2, d2, u2, c2),
            (a3, l3, r3, p3, d3, u3, c3),
            (a4, l4, r4, p4, d4, u4, c4),
        ) = self.stages
        rudder_left, thrust_right = self.first_actuators
        rudder, thrust = self.actuator_rows
        copyto, absolute, multiply = np.copyto, np.abs, np.multiply
        copyto(rudder_left, rudder)
        copyto(thrust_right, thrust)
        # Per stage (inlined, a call costs as much as a ufunc here): the |u| left factors, the products of the
        # row selections, the cubic feature; then the product that gives the next stage's row selections.
        absolute(a1, out=a1)
        multiply(l1, r1, out=p1)
        multiply(d1, u1, out=c1)
        product(to_stage_2, x1, out=stage)
        absolute(a2, out=a2)
        multiply(l2, r2, out=p2)
        multiply(d2, u2, out=c2)
        product(to_stage_3, x2, out=stage)
        absolute(a3, out=a3)
        multiply(l3, r3, out=p3)
        multiply(d3, u3, out=c3)
        product(to_stage_4, x3, out=stage)
        absolute(a4, out=a4)
        multiply(l4, r4, out=p4)
        multiply(d4, u4, out=c4)
        product(to_end, x4, out=out)


def _sync_trig(heading: NDArray[np.float64], trig: NDArray[np.float64]) -> None:
    """Set the cos/sin rows of a working array from its heading row, in place.

    :param heading: (..., 1, N) heading row
    :param trig: (..., 2, N) cos/sin rows
    """
    np.subtract(heading, _TRIG_PHASE_RAD, out=trig)
    np.cos(trig, out=trig)


def _step_count(duration_s: float, step_s: float) -> int:
    """Number of sub-steps of ``step_s`` in ``duration_s``.

    :param duration_s: duration [s]
    :param step_s: integration step [s]
    :return: duration / step_s
    :raises ValueError: unless a positive multiple of step_s within 1e-9 steps
    """
    if not (isinstance(duration_s, int | float) and math.isfinite(duration_s) and duration_s > 0.0):
        raise ValueError(f"duration_s must be a finite number > 0, got {duration_s!r}")
    ratio = duration_s / step_s
    n_steps = round(ratio)
    if n_steps < 1 or abs(ratio - n_steps) > 1e-9:
        raise ValueError(f"duration_s must be a positive multiple of step_s = {step_s} s, got {duration_s!r}")
    return n_steps


class _FusedIntegrator:
    """The sub-step loop of :meth:`FleetDynamics.advance`: autopilot demand (within the magnitude limits) -> rate limit
    -> fused RK4 step with the actuators held, on two buffers that take turns (one step's output is the next one's
    input), unstacked or stacked over scenes.

    :param matrices: from :func:`_rk4_matrices` with the autopilot read-out (2-D, or stacked per vessel)
    :param batched: whether the matrices are per vessel
    :param autopilot: the autopilot, with ``batch_shape`` (n_scenes,) for a stack of scenes
    :param step_s: integration step [s]
    :param n_scenes: number of stacked scenes, None for one fleet
    """

    def __init__(
        self,
        matrices: tuple[NDArray[np.float64], ...],
        batched: bool,
        autopilot: HeadingSpeedAutopilot,
        step_s: float,
        n_scenes: int | None = None,
    ) -> None:
        n, n_readouts = autopilot.n_vessels, _N_SIGNAL + 4
        self.matrices = matrices
        self.autopilot = autopilot
        self.buffers = tuple(_Rk4Buffer(n, _N_SIGNAL, n_readouts, batched, n_scenes) for _ in range(2))
        # Per buffer: autopilot signal, rate-limit bounds, and the signal offsets the autopilot updates.
        self.views = tuple(
            (
                b.readouts[..., :_N_SIGNAL, :],
                b.readouts[..., _N_SIGNAL : _N_SIGNAL + 2, :],
                b.readouts[..., _N_SIGNAL + 2 :, :],
                b.offsets,
            )
            for b in self.buffers
        )
        self.integration_gains = autopilot.integration_gains(step_s)

    def run(
        self,
        work: NDArray[np.float64],
        heading_ref: NDArray[np.float64],
        speed_ref: NDArray[np.float64],
        n_steps: int,
        moving: NDArray[np.bool_] | None,
    ) -> None:
        """Advance a working array by ``n_steps`` sub-steps, in place (validated set-points; the drift rows held).

        :param work: (..., 13, N) working array
        :param heading_ref: (..., N) heading set-points [rad]
        :param speed_ref: (..., N) surge-speed set-points [m/s]
        :param n_steps: number of sub-steps
        :param moving: (..., 1, N) vessels that move (the others keep state, actuators and integrators), all when None
        """
        buffer, spare = self.buffers
        views, spare_views = self.views
        np.copyto(buffer.work, work)
        _sync_trig(buffer.heading_row, buffer.trig)
        autopilot = self.autopilot
        autopilot.signal_offset(buffer.heading, heading_ref, speed_ref, buffer.offsets)
        np.copyto(spare.offsets, buffer.offsets)  # the set-point rows stay, the demand offsets are rewritten each step
        integration_gains, matrices = self.integration_gains, self.matrices
        buffer.product(matrices[0], buffer.start_operands[0], out=buffer.start_operands[1])
        for _ in range(n_steps):
            signal, low, high, offsets = views
            demand = autopilot.saturate(signal, integration_gains, moving, offsets)
            actuators = buffer.actuators
            np.maximum(demand, low, out=actuators)
            np.minimum(actuators, high, out=actuators)
            buffer.step(matrices, spare.outputs)
            buffer, spare, views, spare_views = spare, buffer, spare_views, views
        np.copyto(buffer.heading, wrap_angle_rad(buffer.heading))
        # Sway and yaw rate that decay towards 0 (a vessel exactly on course) would reach subnormal floats, whose
        # arithmetic is many times slower; values this small are physically 0.
        decaying = buffer.decaying
        decaying[np.abs(decaying) < _FLUSH_TO_ZERO] = 0.0
        if moving is None:
            np.copyto(work, buffer.work)
        else:
            np.copyto(work, buffer.work, where=moving)


class _CompiledIntegrator:
    """The sub-step loop of :meth:`FleetDynamics.advance` as the compiled kernel
    :func:`~eadrl.envs.maritime.compiled.advance_fleets`, over stacks of scenes whose vessel column j has the model,
    the gains and the read-out of vessel j of the given ones.

    :param forms: one quadratic form A (29, 13) per vessel column (:func:`_quadratic_form`)
    :param models: one model per vessel column (the actuator rate limits)
    :param autopilot: the autopilot of the vessel columns (its control law)
    :param step_s: integration step [s]
    """

    _PRODUCTS = (
        np.array([pair[0] for pair in _PRODUCTS], dtype=np.intp),
        np.array([pair[1] for pair in _PRODUCTS], dtype=np.intp),
        (_ABS_LEFT.start, _ABS_LEFT.stop),
    )

    def __init__(
        self,
        forms: Sequence[NDArray[np.float64]],
        models: Sequence[VesselModel],
        autopilot: HeadingSpeedAutopilot,
        step_s: float,
    ) -> None:
        # The cubic feature is the last pair (delta u) times its right factor u (what the kernel computes).
        assert _DUU == _N_PAIRS and _DU == _N_PAIRS - 1 and (_DRIFT_NORTH, _DRIFT_EAST) == (11, 12)
        # The entries that any column's form has, in row-major order (each column's own entries in its own order),
        # with every column's values (zeros where its form has none).
        stack = np.stack(forms)
        rows, cols = np.nonzero((stack != 0.0).any(axis=0))
        self.form = (rows.astype(np.intp), cols.astype(np.intp), np.ascontiguousarray(stack[:, rows, cols].T))
        self.law = tuple(np.ascontiguousarray(array) for array in autopilot.law(step_s))
        self.rate_step = np.array([[m.max_rudder_rate_rad_s, m.max_thrust_rate_n_s] for m in models]).T * step_s
        self.step_s = step_s

    def run(
        self,
        work: NDArray[np.float64],
        integrators: NDArray[np.float64],
        heading_ref: NDArray[np.float64],
        speed_ref: NDArray[np.float64],
        moving: NDArray[np.bool_],
        counts: NDArray[np.intp],
        n_steps: int,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Advance (S, 13, N) working arrays and their (S, 2, N) autopilot integrators by ``n_steps`` sub-steps, in
        place (validated (S, N) set-points; the vessels not ``moving`` and the columns beyond ``counts`` untouched).

        :return: the new (S, N, 2) velocities [m/s] and (S, N) speeds [m/s] over ground, read-only
        """
        n_scenes, _, n = work.shape
        velocity, speed = np.empty((n_scenes, n, 2)), np.empty((n_scenes, n))
        kernels.advance_fleets(
            work, integrators, heading_ref, speed_ref, moving, counts, n_steps, self.step_s, self.form, self._PRODUCTS,
            self.law, self.rate_step, (velocity, speed),
        )  # fmt: skip
        velocity.flags.writeable = speed.flags.writeable = False
        return velocity, speed


class FleetDynamics:
    """All vessels of one scene: state (N, 6) in :data:`STATE_FIELDS` order, actuators, autopilot, drift, RK4.

    State, actuators and drift live in one (13, N) float64 array (module docstring); :attr:`state`, :attr:`thrust_n`
    and :attr:`rudder_rad` are read-only live views of it, updated in place by :meth:`advance` (copy them to keep a
    snapshot). The surge and sway in :attr:`state` are through the water; :attr:`velocity_ned_m_s` and
    :attr:`speed_m_s` are over ground (drift included), computed once per state and then returned as the same
    read-only array until the state changes. Before the first :meth:`reset` all vessels are at rest at the origin,
    heading north.

    :param models: one vessel model per vessel (N >= 1; vessels may share a model)
    :param step_s: integration and control step [s]
    :param autopilot: heading-and-speed autopilot built for ``models`` (default gains when None)
    :param drift: current and leeway shared by all vessels; none when None
    :param compiled: run :meth:`advance` with the compiled kernel (needs numba; module docstring) instead of numpy's
        fused products
    :raises ValueError: on no models, a bad step, an autopilot built for other models, or ``compiled`` without numba
    """

    def __init__(
        self,
        models: Sequence[VesselModel],
        step_s: float = 1.0,
        autopilot: HeadingSpeedAutopilot | None = None,
        drift: Drift | None = None,
        compiled: bool = False,
    ) -> None:
        self.models: tuple[VesselModel, ...] = tuple(models)
        self.n_vessels = n = len(self.models)
        if n < 1 or not all(isinstance(model, VesselModel) for model in self.models):
            raise ValueError(f"models: expected a sequence of at least one VesselModel, got {models!r}")
        if drift is not None and not isinstance(drift, Drift):
            raise ValueError(f"drift: expected a Drift or None, got {drift!r}")
        self.step_s = check_step(step_s)
        if compiled:
            kernels.require_numba("FleetDynamics(compiled=True)")
        self.compiled = compiled
        self.drift = drift
        self.autopilot = HeadingSpeedAutopilot(self.models) if autopilot is None else autopilot
        self.autopilot.reset()
        self._forms = {model: _quadratic_form(model) for model in self.models}
        self._form_stack = np.stack([self._forms[model] for model in self.models])
        self._pure: tuple[float, tuple[NDArray[np.float64], ...], bool] | None = None
        self._configure_autopilot()
        self._finite = np.empty((2, n), dtype=bool)  # scratch of the set-point checks
        self._all_moving, self._count = np.ones((1, n), dtype=bool), np.array([n], dtype=np.intp)  # of the compiled kernel

        def column(values: Sequence[float]) -> NDArray[np.float64]:
            return np.array(values, dtype=np.float64)

        models_ = self.models
        self._max_thrust = column([m.max_thrust_n for m in models_])
        self._trim = (
            column([m.damping_matrix[0, 0] for m in models_]),
            column([m.speed_damping_matrix[0, 0] for m in models_]),
            column([m.mass_matrix[1, 1] for m in models_]),
            column([m.mass_matrix[1, 2] for m in models_]),
        )
        self._time_s = 0.0
        self._work = np.zeros((_N_WORK, n))
        self._work[_ONE] = 1.0
        _sync_trig(self._work[2:3], self._work[_TRIG])
        self._set_drift(0.0)
        self._state_view = self._read_only(self._work[:_N_STATE].T)
        self._thrust_view = self._read_only(self._work[_THRUST])
        self._rudder_view = self._read_only(self._work[_RUDDER])
        self._velocity: NDArray[np.float64] | None = None
        self._speed: NDArray[np.float64] | None = None

    @property
    def state(self) -> NDArray[np.float64]:
        """(N, 6) state in :data:`STATE_FIELDS` order [m, m, rad, m/s, m/s, rad/s], heading in [-pi, pi); read-only."""
        return self._state_view

    @property
    def thrust_n(self) -> NDArray[np.float64]:
        """(N,) thrust applied over the last step [N]; read-only."""
        return self._thrust_view

    @property
    def rudder_rad(self) -> NDArray[np.float64]:
        """(N,) rudder angle applied over the last step [rad], positive turns to starboard; read-only."""
        return self._rudder_view

    @property
    def time_s(self) -> float:
        """Time since the last :meth:`reset` [s] (the clock of a tidal stream)."""
        return self._time_s

    @property
    def drift_ned_m_s(self) -> NDArray[np.float64]:
        """(N, 2) drift velocity over ground (north, east) held now [m/s]; a copy."""
        return self._work[_DRIFT].T.copy()

    @property
    def velocity_ned_m_s(self) -> NDArray[np.float64]:
        """(N, 2) velocity over ground (north, east), ``R(psi) [u, v] + drift`` [m/s]; read-only."""
        velocity = self._velocity
        if velocity is None:
            work = self._work
            # (u + i v) exp(i psi) = (u cos - v sin) + i (u sin + v cos)
            body = work[3] + 1j * work[4]
            body *= np.exp(1j * work[2])
            velocity = body.view(np.float64).reshape(self.n_vessels, 2)
            velocity += work[_DRIFT].T
            velocity = self._velocity = self._read_only(velocity)
        return velocity

    @property
    def course_rad(self) -> NDArray[np.float64]:
        """(N,) course over ground, clockwise from north, in [-pi, pi) [rad]."""
        velocity = self.velocity_ned_m_s
        return wrap_angle_rad(np.arctan2(velocity[:, 1], velocity[:, 0]))

    @property
    def speed_m_s(self) -> NDArray[np.float64]:
        """(N,) speed over ground [m/s]; read-only."""
        speed = self._speed
        if speed is None:
            velocity = self.velocity_ned_m_s
            speed = self._speed = self._read_only(np.hypot(velocity[:, 0], velocity[:, 1]))
        return speed

    def reset(self, state: ArrayLike) -> None:
        """Copy in a new state, restart the clock, trim the actuators and reset the autopilot.

        The thrust is set to the value that holds each vessel's current surge speed through the water (``u_dot = 0``:
        ``R(u) - (m22 v + m23 r) r``, limited to [0, max_thrust_n]), the rudder to 0. Headings are wrapped.

        :param state: (N, 6) state in :data:`STATE_FIELDS` order
        :raises ValueError: on a wrong shape or a non-finite entry
        """
        new = check_state(state, self.n_vessels)
        work = self._work
        work[:_N_STATE] = new.T
        work[2] = wrap_angle_rad(new[:, 2])
        linear, quadratic, m22, m23 = self._trim
        surge, sway, yaw_rate = new[:, 3], new[:, 4], new[:, 5]
        resistance = (linear + quadratic * np.abs(surge)) * surge
        work[_THRUST] = np.clip(resistance - (m22 * sway + m23 * yaw_rate) * yaw_rate, 0.0, self._max_thrust)
        work[_RUDDER] = 0.0
        _sync_trig(work[2:3], work[_TRIG])
        self._time_s = 0.0
        self._set_drift(0.0)
        self.autopilot.reset()
        self._velocity = self._speed = None

    def place(self, indices: NDArray[np.intp], position_m: ArrayLike, heading_rad: ArrayLike, speed_m_s: ArrayLike) -> None:
        """Put vessels ``indices`` at a given pose moving straight ahead over ground (yaw rate 0; with a drift, the
        velocity through the water is set so that the velocity over ground is ``speed_m_s`` along the heading):
        kinematic replay of recorded tracks. Their actuators are left as they are; keep them inactive in
        :meth:`advance`.

        :param indices: (M,) vessel indices
        :param position_m: (M, 2) north/east positions [m]
        :param heading_rad: (M,) headings [rad]
        :param speed_m_s: (M,) speeds over ground along the heading [m/s]
        """
        position = np.asarray(position_m, dtype=np.float64)
        heading = np.asarray(heading_rad, dtype=np.float64)
        speed = np.asarray(speed_m_s, dtype=np.float64)
        m = len(indices)
        if position.shape != (m, 2) or heading.shape != (m,) or speed.shape != (m,):
            raise ValueError(
                f"place: expected positions (M, 2), headings (M,), speeds (M,) for M = {m} vessels, got "
                f"{position.shape}, {heading.shape}, {speed.shape}"
            )
        work = self._work
        work[0:2, indices] = position.T
        work[2, indices] = wrap_angle_rad(heading)
        drift_north, drift_east = work[_DRIFT_NORTH, indices], work[_DRIFT_EAST, indices]
        cos, sin = np.cos(heading), np.sin(heading)
        work[_SURGE, indices] = speed - (drift_north * cos + drift_east * sin)
        work[_SWAY, indices] = drift_north * sin - drift_east * cos
        work[_YAW_RATE, indices] = 0.0
        _sync_trig(work[2:3], work[_TRIG])
        self._velocity = self._speed = None

    def derivative(self, state: ArrayLike, thrust_n: ArrayLike, rudder_rad: ArrayLike) -> NDArray[np.float64]:
        """Time derivative of the state for given actuator values and the drift held now (pure; inputs not saturated).

        :param state: (N, 6) state in :data:`STATE_FIELDS` order
        :param thrust_n: (N,) thrust >= 0 [N]
        :param rudder_rad: (N,) rudder angle [rad]
        :return: (N, 6) time derivative [m/s, m/s, rad/s, m/s^2, m/s^2, rad/s^2]
        :raises ValueError: on wrong shapes, non-finite entries or a negative thrust
        """
        work = self._work_from(state, thrust_n, rudder_rad)
        left, right = _SELECT[:_N_PAIRS] @ work, _SELECT[_N_PAIRS:] @ work
        left[_ABS_LEFT] = np.abs(left[_ABS_LEFT])
        pairs = left * right
        features = np.concatenate((work, pairs, pairs[_DU : _DU + 1] * right[_DU : _DU + 1]))
        return np.einsum("nfw,fn->nw", self._form_stack[:, :, :_N_STATE], features)

    def rk4_step(self, state: ArrayLike, thrust_n: ArrayLike, rudder_rad: ArrayLike, dt_s: float) -> NDArray[np.float64]:
        """One RK4 step with the actuators and the drift held constant (pure; the inputs are not saturated).

        :param state: (N, 6) state in :data:`STATE_FIELDS` order
        :param thrust_n: (N,) thrust >= 0 [N]
        :param rudder_rad: (N,) rudder angle [rad]
        :param dt_s: step [s]
        :return: (N, 6) state after ``dt_s``, heading wrapped to [-pi, pi)
        :raises ValueError: on wrong shapes, non-finite entries, a negative thrust or a non-positive step
        """
        dt_s = check_step(dt_s)
        work = self._work_from(state, thrust_n, rudder_rad)
        if self._pure is None or self._pure[0] != dt_s:
            no_readout = np.zeros((0, _N_WORK))
            build = {model: _rk4_matrices(form, dt_s, no_readout) for model, form in self._forms.items()}
            self._pure = (dt_s, *_fleet_matrices(self.models, build))
        _, matrices, batched = self._pure
        buffer = _Rk4Buffer(self.n_vessels, 0, 0, batched)
        buffer.work[...] = work
        buffer.product(matrices[0], buffer.start_operands[0], out=buffer.start_operands[1])
        result = np.empty((_N_WORK + 2 * _N_PAIRS, self.n_vessels))
        buffer.step(matrices, result.T[..., None] if batched else result)
        new = result[:_N_STATE].T.copy()
        new[:, 2] = wrap_angle_rad(new[:, 2])
        return new

    def advance(
        self, heading_ref_rad: ArrayLike, speed_ref_m_s: ArrayLike, duration_s: float, active: ArrayLike | None = None
    ) -> None:
        """Carry out heading and speed set-points for ``duration_s``, in place.

        Each of the ``duration_s / step_s`` sub-steps runs: autopilot demand (within the magnitude limits) -> rate
        limit -> RK4 with the actuators held. The drift is held at its value at the middle of the call. Vessels with
        ``active`` False are left exactly unchanged (state, actuators and autopilot integrators).

        :param heading_ref_rad: (N,) heading set-points [rad]
        :param speed_ref_m_s: (N,) surge-speed set-points (through the water) >= 0 [m/s]
        :param duration_s: a positive multiple of ``step_s`` (within 1e-9 steps) [s]
        :param active: (N,) bool mask, all vessels when None
        :raises ValueError: on wrong shapes, non-finite or negative set-points, or a bad duration
        """
        n = self.n_vessels
        heading_ref = np.asarray(heading_ref_rad, dtype=np.float64)
        speed_ref = np.asarray(speed_ref_m_s, dtype=np.float64)
        finite = self._finite
        if (
            heading_ref.shape != (n,)
            or speed_ref.shape != (n,)
            or not (np.isfinite(heading_ref, out=finite[0]).all() and np.isfinite(speed_ref, out=finite[1]).all())
            or speed_ref.min() < 0.0
        ):
            self._check_set_points(heading_ref, speed_ref)
        n_steps = _step_count(duration_s, self.step_s)
        mask = self._mask(active)
        if self.autopilot is not self._configured_autopilot:
            self._configure_autopilot()
        if self.drift is not None and not self.drift.is_constant:
            self._set_drift(self._time_s + 0.5 * n_steps * self.step_s)
        if isinstance(self._integrator, _CompiledIntegrator):
            moving = self._all_moving if mask is None else mask[None, :]
            velocity, speed = self._integrator.run(
                self._work[None], self.autopilot.integrators[None], heading_ref[None], speed_ref[None], moving, self._count,
                n_steps,
            )  # fmt: skip
            self._time_s += n_steps * self.step_s
            self._velocity, self._speed = velocity[0], speed[0]
            return
        self._integrator.run(self._work, heading_ref, speed_ref, n_steps, None if mask is None else mask[None, :])
        self._time_s += n_steps * self.step_s
        self._velocity = self._speed = None

    def _set_drift(self, time_s: float) -> None:
        """Hold the drift velocity at ``time_s`` in the working array (zero without a drift).

        :param time_s: time since the last reset [s]
        """
        if self.drift is not None:
            self._work[_DRIFT] = self.drift.velocity_ned_m_s(time_s)[:, None]

    def _configure_autopilot(self) -> None:
        """Build the fused step (or the compiled one) for :attr:`autopilot` (again when another autopilot has been
        assigned)."""
        autopilot = self._configured_autopilot = self.autopilot
        if autopilot.n_vessels != self.n_vessels or any(
            a is not b for a, b in zip(autopilot.models, self.models, strict=True)
        ):
            raise ValueError("autopilot was built for other vessel models than this fleet's")
        if self.compiled:
            self._integrator: _FusedIntegrator | _CompiledIntegrator = _CompiledIntegrator(
                [self._forms[m] for m in self.models], self.models, autopilot, self.step_s
            )
            return
        keys = list(zip(self.models, autopilot.gains, strict=True))
        build: dict[tuple[VesselModel, AutopilotGains], tuple[NDArray[np.float64], ...]] = {}
        for i, key in enumerate(keys):
            if key not in build:
                build[key] = _rk4_matrices(self._forms[key[0]], self.step_s, self._readout(i))
        matrices, batched = _fleet_matrices(keys, build)
        self._integrator = _FusedIntegrator(matrices, batched, autopilot, self.step_s)

    def _readout(self, vessel: int) -> NDArray[np.float64]:
        """Read-outs of each new working array of one vessel, from ``[offsets; x]``: the autopilot signal (offset plus
        its feedback read-out) and the rate-limit bounds ``actuators -/+`` the largest change per step.

        :param vessel: vessel index
        :return: (8, 4 + 13) read-out matrix
        """
        model = self.models[vessel]
        rate_step = np.array([model.max_rudder_rate_rad_s, model.max_thrust_rate_n_s]) * self.step_s
        readout = np.zeros((_N_SIGNAL + 4, _N_SIGNAL + _N_WORK))
        readout[:_N_SIGNAL, :_N_SIGNAL] = np.eye(_N_SIGNAL)
        inputs = slice(_N_SIGNAL + _AUTOPILOT_INPUTS.start, _N_SIGNAL + _AUTOPILOT_INPUTS.stop)
        readout[:_N_SIGNAL, inputs] = self.autopilot.feedback_gains[vessel]
        for row, sign in ((_N_SIGNAL, -1.0), (_N_SIGNAL + 2, 1.0)):  # low, high: [rudder, thrust] each
            readout[row : row + 2, _N_SIGNAL + _RUDDER : _N_SIGNAL + _THRUST + 1] = np.eye(2)
            readout[row : row + 2, _N_SIGNAL + _ONE] = sign * rate_step
        return readout

    def _check_set_points(self, heading_ref: NDArray[np.float64], speed_ref: NDArray[np.float64]) -> None:
        """Raise the error that describes bad set-points.

        :param heading_ref: heading set-points as given
        :param speed_ref: speed set-points as given
        :raises ValueError: on a wrong shape, a non-finite or a negative entry
        """
        check_vector("heading_ref_rad", heading_ref, self.n_vessels)
        check_vector("speed_ref_m_s", speed_ref, self.n_vessels)
        if speed_ref.min() < 0.0:
            raise ValueError(f"speed_ref_m_s must be >= 0 (no astern thrust), got {speed_ref!r}")

    def _mask(self, active: ArrayLike | None) -> NDArray[np.bool_] | None:
        """Validate the active mask; None stands for "all active".

        :param active: (N,) bool mask or None
        :return: the mask, or None when every vessel is active
        :raises ValueError: on a wrong shape or dtype
        """
        if active is None:
            return None
        mask = np.asarray(active)
        if mask.shape != (self.n_vessels,) or mask.dtype != np.bool_:
            raise ValueError(f"active must be a bool array of shape ({self.n_vessels},), got {mask.dtype} {mask.shape}")
        return None if mask.all() else mask

    def _work_from(self, state: ArrayLike, thrust_n: ArrayLike, rudder_rad: ArrayLike) -> NDArray[np.float64]:
        """Build a working array from a state, actuator values and the drift held now.

        :param state: (N, 6) state
        :param thrust_n: (N,) thrust >= 0 [N]
        :param rudder_rad: (N,) rudder angle [rad]
        :return: (13, N) working array, trigonometric rows set
        :raises ValueError: on wrong shapes, non-finite entries or a negative thrust
        """
        n = self.n_vessels
        valid = check_state(state, n)
        thrust = check_vector("thrust_n", thrust_n, n)
        if thrust.min() < 0.0:
            raise ValueError(f"thrust_n must be >= 0 (the models have no astern thrust), got {thrust!r}")
        work = np.empty((_N_WORK, n))
        work[:_N_STATE] = valid.T
        work[_ONE] = 1.0
        work[_THRUST] = thrust
        work[_RUDDER] = check_vector("rudder_rad", rudder_rad, n)
        work[_DRIFT] = self._work[_DRIFT]
        _sync_trig(work[2:3], work[_TRIG])
        return work

    @staticmethod
    def _read_only(array: NDArray[np.float64]) -> NDArray[np.float64]:
        """Mark an array (or a view of the working array) read-only.

        :param array: array or view
        :return: the same array, not writeable
        """
        array.flags.writeable = False
        return array


class StackedFleetDynamics:
    """The fleets of many scenes in stacked arrays, each scene advanced exactly (bit for bit) as its own
    :class:`FleetDynamics`.

    Every vessel of every scene has one vessel model and one set of autopilot gains, and a scene's drift is constant
    (none, or one without a tidal table). Scene s holds ``counts[s]`` vessels, loaded from a FleetDynamics
    (:meth:`load`, e.g. right after its reset); the arrays have ``max_vessels`` columns, and the columns beyond a
    scene's count (padding) stay at rest at the origin.

    Exactness: a FleetDynamics multiplies its fused-step matrices with (rows, N) buffers in one BLAS product whose
    rounding depends on N (OpenBLAS's kernels treat blocks of columns of different widths differently), so the
    scenes of one vessel count are advanced together by one ``np.matmul`` over them, one such product per scene.
    With ``compiled=True`` all scenes are advanced by one call of the compiled kernel, each vessel as a compiled
    FleetDynamics advances it (bit for bit: the kernel gives every vessel the same operations whichever vessels share
    the call).

    :param n_scenes: number of scenes S
    :param max_vessels: most vessels in a scene N
    :param model: the vessel model of every vessel
    :param gains: the autopilot gains of every vessel
    :param step_s: integration and control step [s]
    :param compiled: advance with the compiled kernel (needs numba) instead of numpy's fused products
    :raises ValueError: on no scenes or vessels, a bad step, or ``compiled`` without numba
    """

    def __init__(
        self,
        n_scenes: int,
        max_vessels: int,
        model: VesselModel,
        gains: AutopilotGains,
        step_s: float = 1.0,
        compiled: bool = False,
    ) -> None:
        if n_scenes < 1 or max_vessels < 1:
            raise ValueError(f"StackedFleetDynamics: need n_scenes >= 1 and max_vessels >= 1, got {n_scenes}, {max_vessels}")
        self.n_scenes, self.max_vessels = n_scenes, max_vessels
        self.model, self.gains, self.step_s = model, gains, check_step(step_s)
        template = FleetDynamics([model], self.step_s, autopilot=HeadingSpeedAutopilot([model], [gains]), compiled=compiled)
        self._compiled: _CompiledIntegrator | None = None
        if isinstance(template._integrator, _CompiledIntegrator):
            autopilot = HeadingSpeedAutopilot([model] * max_vessels, [gains] * max_vessels)
            form = template._forms[model]
            self._compiled = _CompiledIntegrator([form] * max_vessels, [model] * max_vessels, autopilot, self.step_s)
        else:
            self._matrices = template._integrator.matrices  # shared: the model's, with the autopilot read-out
        #: vessels per scene
        self.counts = np.zeros(n_scenes, dtype=np.intp)
        self._work = np.zeros((n_scenes, _N_WORK, max_vessels))
        self._work[:, _ONE] = 1.0
        _sync_trig(self._work[:, 2:3], self._work[:, _TRIG])
        self._integrators = np.zeros((n_scenes, 2, max_vessels))
        self._groups: list[tuple[int, NDArray[np.intp]]] = []  # (vessel count, its scenes)
        self._vessels = np.zeros((n_scenes, max_vessels), dtype=bool)  # the columns that hold a vessel
        self._stacks: dict[int, tuple[int, _FusedIntegrator]] = {}  # per vessel count: (scenes, integrator)
        self._state_view = FleetDynamics._read_only(self._work[:, :_N_STATE].swapaxes(1, 2))
        self._thrust_view = FleetDynamics._read_only(self._work[:, _THRUST])
        self._rudder_view = FleetDynamics._read_only(self._work[:, _RUDDER])
        self._velocity: NDArray[np.float64] | None = None
        self._speed: NDArray[np.float64] | None = None

    @property
    def state(self) -> NDArray[np.float64]:
        """(S, N, 6) state in :data:`STATE_FIELDS` order, heading in [-pi, pi); read-only live view."""
        return self._state_view

    @property
    def thrust_n(self) -> NDArray[np.float64]:
        """(S, N) thrust applied over the last step [N]; read-only."""
        return self._thrust_view

    @property
    def rudder_rad(self) -> NDArray[np.float64]:
        """(S, N) rudder angle applied over the last step [rad]; read-only."""
        return self._rudder_view

    @property
    def velocity_ned_m_s(self) -> NDArray[np.float64]:
        """(S, N, 2) velocity over ground (north, east), as :attr:`FleetDynamics.velocity_ned_m_s` computes it [m/s];
        read-only."""
        velocity = self._velocity
        if velocity is None:
            work = self._work
            body = work[:, 3] + 1j * work[:, 4]
            body *= np.exp(1j * work[:, 2])
            velocity = body.view(np.float64).reshape(self.n_scenes, self.max_vessels, 2)
            velocity += work[:, _DRIFT].swapaxes(1, 2)
            velocity = self._velocity = FleetDynamics._read_only(velocity)
        return velocity

    @property
    def speed_m_s(self) -> NDArray[np.float64]:
        """(S, N) speed over ground [m/s]; read-only."""
        speed = self._speed
        if speed is None:
            velocity = self.velocity_ned_m_s
            speed = self._speed = FleetDynamics._read_only(np.hypot(velocity[..., 0], velocity[..., 1]))
        return speed

    def load(self, scene: int, fleet: FleetDynamics) -> None:
        """Make scene ``scene`` carry on from ``fleet``'s state, actuators, drift and autopilot integrators.

        :param scene: scene index
        :param fleet: a fleet of at most ``max_vessels`` vessels of this stack's model, gains and step
        :raises ValueError: on another model, gains or step, a tidal drift, or too many vessels
        """
        n = fleet.n_vessels
        if (
            n > self.max_vessels
            or fleet.step_s != self.step_s
            or any(model is not self.model for model in fleet.models)
            or any(gains != self.gains for gains in fleet.autopilot.gains)
            or (fleet.drift is not None and not fleet.drift.is_constant)
        ):
            raise ValueError(
                f"StackedFleetDynamics.load: expected at most {self.max_vessels} vessels of model {self.model.name!r} "
                f"with one set of autopilot gains, step {self.step_s} s and a constant drift, got {n} vessels "
                f"({', '.join(sorted({m.name for m in fleet.models}))}), step {fleet.step_s} s"
            )
        work = self._work[scene]
        work[:] = 0.0
        work[_ONE] = 1.0
        work[_COS] = 1.0
        work[:, :n] = fleet._work
        self._integrators[scene] = 0.0
        self._integrators[scene, :, :n] = fleet.autopilot.integrators
        if self.counts[scene] != n:
            self.counts[scene] = n
            self._groups = [(int(c), np.flatnonzero(self.counts == c)) for c in np.unique(self.counts) if c > 0]
            self._vessels = np.arange(self.max_vessels) < self.counts[:, None]
        self._velocity = self._speed = None

    def advance(self, heading_ref_rad: ArrayLike, speed_ref_m_s: ArrayLike, duration_s: float, moving: ArrayLike) -> None:
        """Carry out heading and speed set-points for ``duration_s`` in every scene, in place (see
        :meth:`FleetDynamics.advance`; entries of padding columns are ignored).

        :param heading_ref_rad: (S, N) heading set-points [rad]
        :param speed_ref_m_s: (S, N) surge-speed set-points (through the water) >= 0 [m/s]
        :param duration_s: a positive multiple of ``step_s`` (within 1e-9 steps) [s]
        :param moving: (S, N) bool, the vessels that move (the others keep state, actuators and integrators)
        :raises ValueError: on wrong shapes, non-finite or negative set-points of vessels, or a bad duration
        """
        shape = (self.n_scenes, self.max_vessels)
        heading_ref = np.asarray(heading_ref_rad, dtype=np.float64)
        speed_ref = np.asarray(speed_ref_m_s, dtype=np.float64)
        mask = np.asarray(moving)
        if heading_ref.shape != shape or speed_ref.shape != shape or mask.shape != shape or mask.dtype != np.bool_:
            raise ValueError(
                f"advance: expected (S, N) = {shape} set-points and a bool moving mask, got {heading_ref.shape}, "
                f"{speed_ref.shape} and {mask.dtype} {mask.shape}"
            )
        n_steps = _step_count(duration_s, self.step_s)
        if self._compiled is not None:
            vessels = self._vessels
            headings, speeds = heading_ref[vessels], speed_ref[vessels]
            if not (np.isfinite(headings).all() and np.isfinite(speeds).all() and speeds.min(initial=0.0) >= 0.0):
                raise ValueError(f"advance: set-points must be finite (speeds >= 0), got {headings!r} and {speeds!r}")
            self._velocity, self._speed = self._compiled.run(
                self._work, self._integrators, heading_ref, speed_ref, mask, self.counts, n_steps
            )
            return
        for count, scenes in self._groups:
            headings, speeds = heading_ref[scenes, :count], speed_ref[scenes, :count]
            if not (np.isfinite(headings).all() and np.isfinite(speeds).all() and speeds.min() >= 0.0):
                raise ValueError(f"advance: set-points must be finite (speeds >= 0), got {headings!r} and {speeds!r}")
            stack = self._stack(count, len(scenes))
            work = self._work[scenes, :, :count]
            stack.autopilot.integrators[...] = self._integrators[scenes, :, :count]
            stack.run(work, headings, speeds, n_steps, mask[scenes, None, :count])
            self._work[scenes, :, :count] = work
            self._integrators[scenes, :, :count] = stack.autopilot.integrators
        self._velocity = self._speed = None

    def _stack(self, count: int, n_scenes: int) -> _FusedIntegrator:
        """The fused integrator of ``n_scenes`` scenes of ``count`` vessels (kept until that number of scenes changes).

        :param count: vessels per scene
        :param n_scenes: scenes
        :return: the integrator, with a stacked autopilot
        """
        cached = self._stacks.get(count)
        if cached is None or cached[0] != n_scenes:
            autopilot = HeadingSpeedAutopilot([self.model] * count, [self.gains] * count, batch_shape=(n_scenes,))
            integrator = _FusedIntegrator(self._matrices, False, autopilot, self.step_s, n_scenes)
            cached = self._stacks[count] = (n_scenes, integrator)
        return cached[1]
