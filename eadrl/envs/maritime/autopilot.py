"""Heading-and-speed autopilot: turns a guidance set-point (heading, speed) into rudder and thrust demands.

* Heading: PID on the wrapped heading error with the derivative taken on the measured yaw rate (no derivative kick on
  set-point steps, no wrap problem)::

      rudder = kp e + ki int(e) dt - kd r,   e = wrap(heading_ref - heading) in [-pi, pi)

  The error is wrapped when a set-point is given (each :meth:`HeadingSpeedAutopilot.command` call, each
  ``FleetDynamics.advance`` call) and then followed continuously over the sub-steps of that call, so a turn in
  progress does not flip direction when the error passes +-pi.

* Speed: surge-speed PI around the steady-state thrust (feed-forward: the resistance ``R(u_ref)``)::

      thrust = R(u_ref) + kp (u_ref - u) + ki int(u_ref - u) dt

Both outputs are saturated to the model limits (rudder in [-max, max], thrust in [0, max]: no astern thrust). Anti-windup
by conditional integration: an integrator is frozen while its error is outside its band or its output is saturated.
The integrators are stored already multiplied by their gains (units of the outputs). The speed loop controls the surge
speed through the water ``u``.

Each vessel has its own model and gains; the default gains of a model are :data:`SUPPLY_VESSEL_GAINS` Froude-scaled to
it (:func:`default_gains`), so a scaled ship gets the same closed loop in ship lengths and Froude-scaled time.

Read-out protocol (how ``FleetDynamics`` runs the autopilot inside its fused RK4 step, public so that nothing reaches
into private names): per step the autopilot works on one (4, N) *signal*, rows ``[unsaturated rudder, unsaturated
thrust, heading error, speed error]``, equal to ``offset + feedback_gains @ [heading, surge, sway, yaw rate]`` per vessel.
:meth:`HeadingSpeedAutopilot.signal_offset` writes the offset when set-points are given (set-point terms plus the
integrators), :meth:`HeadingSpeedAutopilot.saturate` turns a signal into saturated demands and advances the
integrators, updating the offset.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eadrl.envs.maritime.geometry import wrap_angle_rad
from eadrl.envs.maritime.vessel import SUPPLY_VESSEL, VesselModel, check_state, check_step, check_vector


@dataclass(frozen=True)
class AutopilotGains:
    """Gains of the heading PID and the surge-speed PI.

    An integrator only advances while its error is inside its band (conditional integration), so long set-point
    changes, which the saturated and rate-limited actuators carry out slowly, do not wind it up.

    :param heading_kp: rudder per heading error [rad/rad]
    :param heading_ki: rudder per integrated heading error [rad/(rad s)]
    :param heading_kd: rudder per yaw rate [rad/(rad/s)]
    :param heading_integral_band_rad: heading error below which the heading integrator advances [rad]
    :param speed_kp: thrust per surge-speed error [N/(m/s)]
    :param speed_ki: thrust per integrated surge-speed error [N/m]
    :param speed_integral_band_m_s: speed error below which the speed integrator advances [m/s]
    :raises ValueError: unless every gain is finite and >= 0 and every band is > 0 (may be inf)
    """

    heading_kp: float
    heading_ki: float
    heading_kd: float
    heading_integral_band_rad: float
    speed_kp: float
    speed_ki: float
    speed_integral_band_m_s: float

    def __post_init__(self) -> None:
        for field in ("heading_kp", "heading_ki", "heading_kd", "speed_kp", "speed_ki"):
            value = getattr(self, field)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                raise ValueError(f"AutopilotGains.{field} must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, field, float(value))
        for field in ("heading_integral_band_rad", "speed_integral_band_m_s"):
            value = getattr(self, field)
            if not (isinstance(value, int | float) and value > 0.0):
                raise ValueError(f"AutopilotGains.{field} must be a number > 0 (inf allowed), got {value!r}")
            object.__setattr__(self, field, float(value))

    def scaled(self, length_ratio: float, force_ratio: float) -> AutopilotGains:
        """Froude-scaled gains for a ship ``length_ratio`` (lambda) times as long whose masses and forces are
        ``force_ratio`` (phi) times as large (:meth:`VesselModel.scaled`): times scale with lambda^1/2, speeds with
        lambda^1/2, thrust with phi.

        :param length_ratio: lambda > 0
        :param force_ratio: phi > 0
        :return: kd x lambda^1/2, ki (heading) x lambda^-1/2, speed kp x phi lambda^-1/2, speed ki x phi / lambda,
            speed band x lambda^1/2; heading kp and band kept
        """
        root = math.sqrt(length_ratio)
        return AutopilotGains(
            heading_kp=self.heading_kp,
            heading_ki=self.heading_ki / root,
            heading_kd=self.heading_kd * root,
            heading_integral_band_rad=self.heading_integral_band_rad,
            speed_kp=self.speed_kp * force_ratio / root,
            speed_ki=self.speed_ki * force_ratio / length_ratio,
            speed_integral_band_m_s=self.speed_integral_band_m_s * root,
        )


# Gains for SUPPLY_VESSEL with a 1 s control step (shorter steps are fine, much longer ones are not); how they were
# chosen:
# * Heading: PD placed on the sampled (zero-order hold, 1 s) linearised sway-yaw-heading loop, then checked on the
#   nonlinear model with the SOLAS rudder rate over speeds 2-9 m/s and steps 5-90 deg. The plant's gain grows with
#   speed (rudder force ~ U_R^2, hull damping ~ U), so one set of gains is a compromise: with kp = 3, kd = 40 s the
#   closed-loop poles are -1.7, -0.21 and -0.07 1/s at 7 m/s and -0.04 +- 0.02j, -0.24 1/s at 2 m/s (slower, as every
#   ship steers slower at low speed); kd = 20 s gave overshoots of 6-11 deg on large steps above 7 m/s (the rate-
#   limited rudder comes back too late). The integrator is slow (ki = kp / 200 1/s) and only acts within 2 deg, for
#   disturbances (a current, wind).
# * Speed: the feed-forward R(u_ref) holds a speed exactly; kp sets the surge time constant M[0,0] / (D_L[0,0] + kp) =
#   6 s (shorter where the quadratic resistance adds damping); the integrator (ki = kp / 100 1/s, band 0.5 m/s)
#   removes the speed loss in turns.
# Measured values are asserted in tests/envs/maritime/test_autopilot.py.
_SUPPLY_SPEED_KP = float(SUPPLY_VESSEL.mass_matrix[0, 0]) / 6.0 - float(SUPPLY_VESSEL.damping_matrix[0, 0])
SUPPLY_VESSEL_GAINS: AutopilotGains = AutopilotGains(
    heading_kp=3.0,
    heading_ki=3.0 / 200.0,
    heading_kd=40.0,
    heading_integral_band_rad=math.radians(2.0),
    speed_kp=_SUPPLY_SPEED_KP,
    speed_ki=_SUPPLY_SPEED_KP / 100.0,
    speed_integral_band_m_s=0.5,
)


def default_gains(model: VesselModel, reference: AutopilotGains = SUPPLY_VESSEL_GAINS) -> AutopilotGains:
    """``reference`` gains (those of :data:`SUPPLY_VESSEL`) Froude-scaled to ``model`` (lambda = L / 82.45 m, phi =
    M[0,0] ratio).

    Exact for :data:`SUPPLY_VESSEL` and its :meth:`~VesselModel.scaled` copies; for other hulls only a starting point.

    :param model: vessel model
    :param reference: gains for the supply vessel (default :data:`SUPPLY_VESSEL_GAINS`)
    :return: gains
    """
    if model is SUPPLY_VESSEL:
        return reference
    return reference.scaled(
        model.length_m / SUPPLY_VESSEL.length_m, float(model.mass_matrix[0, 0] / SUPPLY_VESSEL.mass_matrix[0, 0])
    )


class HeadingSpeedAutopilot:
    """Vectorised heading PID and surge-speed PI for N vessels, one model and one set of gains each.

    Internally both channels are handled together, channel-major: (2, N) arrays with rows [rudder/heading,
    thrust/speed], one column per vessel; see the read-out protocol in the module docstring. With a ``batch_shape``
    the read-out protocol works on stacks of such arrays, ``(*batch_shape, 4, N)`` signals: the same N vessels in
    several scenes, each with its own integrators (``command`` is for the unstacked autopilot only).

    :param models: one model per vessel (limits, resistance for the thrust feed-forward)
    :param gains: one set for all vessels, one per vessel, or None for :func:`default_gains` of each model
    :param batch_shape: leading axes of the signals and integrators (scenes), none by default
    :raises ValueError: on no models or a gains sequence of another length
    """

    def __init__(
        self,
        models: Sequence[VesselModel],
        gains: AutopilotGains | Sequence[AutopilotGains] | None = None,
        batch_shape: tuple[int, ...] = (),
    ) -> None:
        self.models: tuple[VesselModel, ...] = tuple(models)
        n = len(self.models)
        if n < 1:
            raise ValueError("HeadingSpeedAutopilot needs at least one vessel model")
        if gains is None:
            gains = [default_gains(model) for model in self.models]
        elif isinstance(gains, AutopilotGains):
            gains = [gains] * n
        self.gains: tuple[AutopilotGains, ...] = tuple(gains)
        if len(self.gains) != n:
            raise ValueError(f"gains: expected one AutopilotGains per vessel ({n}), got {len(self.gains)}")
        g = self.gains
        heading_kp, heading_kd = np.array([x.heading_kp for x in g]), np.array([x.heading_kd for x in g])
        speed_kp = np.array([x.speed_kp for x in g])
        feedback = np.zeros((n, 4, 4))  # signal rows from [heading, surge, sway, yaw rate]
        feedback[:, 0, 0], feedback[:, 0, 3], feedback[:, 1, 1] = -heading_kp, -heading_kd, -speed_kp
        feedback[:, 2, 0] = feedback[:, 3, 1] = -1.0
        feedback.flags.writeable = False
        self._feedback = feedback
        # Set-point parts of the unsaturated demands: kp psi_ref and (kp + D_L[0,0] + D_U[0,0] |u_ref|) u_ref.
        self._reference_gains = np.stack(
            (heading_kp, speed_kp + np.array([float(m.damping_matrix[0, 0]) for m in self.models]))
        )
        self._quadratic_resistance = np.array([float(m.speed_damping_matrix[0, 0]) for m in self.models])
        # An error is inside its band when |e| < band, i.e. |e| <= the largest float below the band.
        band = np.nextafter(np.array([[x.heading_integral_band_rad, x.speed_integral_band_m_s] for x in g]).T, 0.0)
        max_rudder = np.array([m.max_rudder_rad for m in self.models])
        self._upper = np.stack((max_rudder, np.array([m.max_thrust_n for m in self.models]), band[0], band[1]))
        self._lower = np.stack((-max_rudder, np.zeros(n), -band[0], -band[1]))
        self._integral_gains = np.stack((np.array([x.heading_ki for x in g]), np.array([x.speed_ki for x in g])))
        self._offset = np.zeros((4, n))  # of the signal in command(); FleetDynamics keeps its own
        self._base = np.zeros((*batch_shape, 2, n))  # set-point part of the unsaturated demands
        self._clipped = np.zeros((*batch_shape, 4, n))
        self._demand_view, self._clipped_error = self._clipped[..., :2, :], self._clipped[..., 2:, :]
        self._within = np.zeros((*batch_shape, 4, n), dtype=bool)
        self._within_limits, self._within_band = self._within[..., :2, :], self._within[..., 2:, :]
        self._free = np.zeros((*batch_shape, 2, n), dtype=bool)
        self._increment = np.zeros((*batch_shape, 2, n))
        self._integral = np.zeros((*batch_shape, 2, n))  # stored multiplied by the gains (units of the outputs)

    @property
    def n_vessels(self) -> int:
        """Number of vessels."""
        return len(self.models)

    @property
    def integrators(self) -> NDArray[np.float64]:
        """``(*batch_shape, 2, N)`` integrator states, stored multiplied by their gains [rudder rad, thrust N]; writeable (to
        carry a scene's autopilot from one stack to another)."""
        return self._integral

    @property
    def feedback_gains(self) -> NDArray[np.float64]:
        """(N, 4, 4) read-only: per vessel, the signal rows per ``[heading, surge, sway, yaw rate]`` (module docstring)."""
        return self._feedback

    def reset(self) -> None:
        """Clear the integrators."""
        self._integral[...] = 0.0

    def command(
        self,
        state: ArrayLike,
        heading_ref_rad: ArrayLike,
        speed_ref_m_s: ArrayLike,
        dt_s: float,
        active: ArrayLike | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Saturated thrust and rudder demands; advances the integrators of the active vessels by ``dt_s``.

        :param state: (N, 6) state in ``STATE_FIELDS`` order
        :param heading_ref_rad: (N,) heading set-points [rad]
        :param speed_ref_m_s: (N,) surge-speed set-points [m/s]
        :param dt_s: time until the next call (integration step of the integrators) [s]
        :param active: (N,) bool mask of vessels whose integrators advance; all when None
        :return: (thrust_n (N,) in [0, max_thrust_n] [N], rudder_rad (N,) in [-max_rudder_rad, max_rudder_rad] [rad])
        :raises ValueError: on wrong shapes, non-finite entries, a bad step, or an autopilot with a ``batch_shape``
        """
        if self._integral.ndim != 2:
            raise ValueError("command() drives an unstacked autopilot; this one has a batch_shape")
        n = self.n_vessels
        valid_state = check_state(state, n)
        heading_ref = check_vector("heading_ref_rad", heading_ref_rad, n)
        speed_ref = check_vector("speed_ref_m_s", speed_ref_m_s, n)
        step = check_step(dt_s)
        integrate = None
        if active is not None:
            mask = np.asarray(active)
            if mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(f"active must be a bool array of shape ({n},), got {mask.dtype} {mask.shape}")
            integrate = mask[None, :]
        offset = self._offset
        self.signal_offset(valid_state[:, 2], heading_ref, speed_ref, offset)
        signal = offset + np.einsum("nij,nj->in", self._feedback, valid_state[:, 2:6])
        demand = self.saturate(signal, self.integration_gains(step), integrate, offset)
        return demand[1].copy(), demand[0].copy()

    def integration_gains(self, dt_s: float) -> NDArray[np.float64]:
        """Integrator gains times the control step, the ``integration_gains`` argument of :meth:`saturate`.

        :param dt_s: control step [s]
        :return: (2, N) [heading, speed] rows
        """
        return self._integral_gains * dt_s

    def law(self, dt_s: float) -> tuple[NDArray[np.float64], ...]:
        """The control law's parameters for a loop that runs the read-out protocol itself (the compiled kernels of
        :mod:`eadrl.envs.maritime.compiled`).

        :param dt_s: control step [s]
        :return: (N, 4, 4) :attr:`feedback_gains`; (2, N) set-point gains of the unsaturated demands (heading kp, speed
            kp + D_L[0,0]); (N,) quadratic resistance D_U[0,0] (times ``|u_ref| u_ref``); (4, N) lower and upper
            limits of the signal (the magnitude limits of the demands, then the integral bands, exclusive); (2, N)
            :meth:`integration_gains`
        """
        return (
            self._feedback,
            self._reference_gains,
            self._quadratic_resistance,
            self._lower,
            self._upper,
            self.integration_gains(dt_s),
        )

    def signal_offset(
        self,
        heading_rad: NDArray[np.float64],
        heading_ref_rad: NDArray[np.float64],
        speed_ref_m_s: NDArray[np.float64],
        out: NDArray[np.float64],
    ) -> None:
        """Write the offset of the signal for held set-points (validated inputs).

        The heading set-point is replaced by the equivalent angle within pi of the current heading, so that later
        errors ``reference - heading`` need no wrapping while the set-point is held.

        :param heading_rad: ``(*batch_shape, N)`` current headings [rad]
        :param heading_ref_rad: ``(*batch_shape, N)`` heading set-points [rad]
        :param speed_ref_m_s: ``(*batch_shape, N)`` surge-speed set-points [m/s]
        :param out: ``(*batch_shape, 4, N)`` receives [set-point part of the unsaturated demands plus the integrators (rows
            rudder, thrust); references heading + wrap(heading_ref - heading), u_ref]
        """
        reference = out[..., 2:, :]
        np.add(heading_rad, wrap_angle_rad(heading_ref_rad - heading_rad), out=reference[..., 0, :])
        reference[..., 1, :] = speed_ref_m_s
        np.multiply(reference, self._reference_gains, out=self._base)
        self._base[..., 1, :] += self._quadratic_resistance * np.abs(speed_ref_m_s) * speed_ref_m_s
        np.add(self._base, self._integral, out=out[..., :2, :])

    def saturate(
        self,
        signal: NDArray[np.float64],
        integration_gains: NDArray[np.float64],
        integrate: NDArray[np.bool_] | None,
        offset: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Saturated demands from a signal; advances the integrators and writes them into the offset.

        :param signal: ``(*batch_shape, 4, N)`` signal of the current state (module docstring)
        :param integration_gains: (2, N) from :meth:`integration_gains`
        :param integrate: ``(*batch_shape, 1, N)`` bool mask of vessels whose integrators advance, all when None
        :param offset: ``(*batch_shape, 4, N)`` or ``(*batch_shape, 2, N)`` offset whose first two rows (demand offsets) are
            updated in place
        :return: ``(*batch_shape, 2, N)`` demands [rudder_rad, thrust_n], a view of internal scratch valid until the next call
        """
        clipped, free = self._clipped, self._free
        np.maximum(signal, self._lower, out=clipped)
        np.minimum(clipped, self._upper, out=clipped)
        # Conditional integration: only while the output is not saturated and the error is inside its band (where
        # the clipped error equals the error).
        np.equal(clipped, signal, out=self._within)
        np.logical_and(self._within_limits, self._within_band, out=free)
        if integrate is not None:
            np.logical_and(free, integrate, out=free)
        np.multiply(self._clipped_error, integration_gains, out=self._increment)
        np.add(self._integral, self._increment, out=self._integral, where=free)
        np.add(self._base, self._integral, out=offset[..., :2, :])
        return self._demand_view
