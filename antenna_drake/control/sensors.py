"""Sensors as a Drake system between the plant and the controller.

:class:`SensorSuite` samples the plant state periodically, each sensor at
its own rate, and outputs what the real parts would report:

=========================  ====  ===================================================================
output port                size  quantity
=========================  ====  ===================================================================
``encoder_leg_lengths``    6     motor-side leg length (m): home length + nut travel (motor encoders)
``load_cell_forces``       6     axial force of each leg spring on its piston (N, positive pushes the
                                 platform away): ``-k q_spring - c qdot_spring``
``imu_attitude``           2     dish roll and pitch (rad): the TRUE angles, an ideal attitude reference
``imu_angular_velocity``   3     dish angular velocity in the platform frame (rad/s): the true rate, an
                                 ideal rate gyro (no bias, no drift)
=========================  ====  ===================================================================

The two IMU ports are idealisations, not models of parts: a real inclinometer reads the specific force
(gravity minus the dish's acceleration), so it is wrong while the dish accelerates, and a real gyro has a
bias that drifts. No shipped controller reads them (the cascade and the Fig. 11 law estimate the pose from
the encoders), the error budget has no attitude-sensor term, and no pointing figure depends on them; a
controller that does read them is fed exact angles plus white noise. Every sensor is one entry of
:mod:`antenna_drake.control.sensor_table`.

Each reading is ``quantise(true value + noise)`` and appears at the output
``latency_samples`` samples after it was taken (a FIFO in the discrete
state; a controller updating at the same instant reads the previous
outputs, so one sample of latency is the minimum). The noise is white,
Gaussian, seeded, and a function of (seed, sensor, sample index) only, drawn
in blocks: a rerun with the same seed gives the same readings bit for bit,
whatever the integrator does.

With locked-actuator legs (``leg_model: ideal_force``) the encoders read the
leg length and the load cells the applied actuator force (input
``actuator_force``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from pydrake.systems.framework import LeafSystem

from antenna_drake import kinematics as kin
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.control.sensor_table import is_built_in, sensor_ports, sensors
from antenna_drake.rotations import rpy_to_rotation_one

#: Output port name -> size, of every sensor of the table (installed plug-ins included; :func:`sensor_ports` at
#: the time of the call also has those registered later).
SENSOR_PORTS = sensor_ports()
_BLOCK = 1024


class _SensorTiming(Protocol):
    """What the suite reads of one sensor's settings to schedule it."""

    latency_samples: int
    sample_period_s: float


class NoiseStream:
    """Deterministic Gaussian noise of one sensor: sample k of stream ``stream_id`` under ``seed``."""

    def __init__(self, seed: int, stream_id: int, width: int, std):
        self._seed, self._id, self._width = int(seed), int(stream_id), int(width)
        self._std = np.broadcast_to(np.asarray(std, float), (width,)).copy()
        self._block, self._values = -1, np.zeros((0, width))
        self.enabled = bool(np.any(self._std > 0))

    def __call__(self, k: int) -> np.ndarray:
        if not self.enabled:
            return np.zeros(self._width)
        b, i = divmod(int(k), _BLOCK)
        return self.block(b)[i]

    def block(self, b: int) -> np.ndarray:
        """Samples ``b * _BLOCK`` to ``(b + 1) * _BLOCK - 1`` as a (_BLOCK, width) array (zeros when disabled)."""
        if not self.enabled:
            return np.zeros((_BLOCK, self._width))
        if b != self._block:
            rng = np.random.default_rng([self._seed, self._id, b])
            self._values = rng.standard_normal((_BLOCK, self._width)) * self._std
            self._block = b
        return self._values


def _quantise(x: np.ndarray, step) -> np.ndarray:
    step = np.asarray(step, float)
    return np.where(step > 0, np.round(x / np.where(step > 0, step, 1.0)) * step, x)


class _Channel:
    """One sensor's sampling: true value, noise, quantisation, FIFO (precomputed for the per-sample path)."""

    def __init__(self, index: int, width: int, latency: int, period_s: float, measure, step, noise: NoiseStream):
        self.index, self.width, self.latency, self.period_s = index, width, latency, float(period_s)
        self.measure, self.noise = measure, noise
        step = np.broadcast_to(np.asarray(step, float), (width,)).copy()
        self.step = step
        self.all_quantised = bool(np.all(step > 0))
        self.inv_step = 1.0 / np.where(step > 0, step, 1.0)

    def reading(self, x, context, t: float) -> np.ndarray:
        k = int(math.floor(t / self.period_s + 0.5))
        v = self.measure(x, context)
        if self.noise.enabled:
            v = v + self.noise(k)
        if self.all_quantised:
            return np.rint(v * self.inv_step) * self.step  # = np.round(., 0), half to even
        return _quantise(v, self.step)


class _ChannelGroup:
    """The channels of one sample rate, sampled together: one noise row, one quantisation for all.

    Elementwise the same arithmetic as :meth:`_Channel.reading` on each channel (a test holds the
    samples equal); used when every channel quantises every entry.
    """

    def __init__(self, channels):
        self.channels = tuple(channels)
        self.period_s = self.channels[0].period_s
        self.fused = all(ch.all_quantised for ch in self.channels)
        self.noisy = any(ch.noise.enabled for ch in self.channels)
        self.step = np.concatenate([ch.step for ch in self.channels])
        self.inv_step = np.concatenate([ch.inv_step for ch in self.channels])
        bounds = np.r_[0, np.cumsum([ch.width for ch in self.channels])]
        self.slices = [(ch, int(a), int(b)) for ch, a, b in zip(self.channels, bounds[:-1], bounds[1:])]
        self._block, self._noise = -1, np.zeros((0, int(bounds[-1])))
        self._buffer = np.zeros(int(bounds[-1]))
        # Optional float path (set by SensorSuite when every channel's true value is affine in the state):
        # measure_floats(x as a list) -> the true values as a list of floats, same arithmetic as the measures.
        self.measure_floats: Callable[[list], list] | None = None
        self._noise_rows: list = []
        self._step_list, self._inv_step_list = self.step.tolist(), self.inv_step.tolist()

    def noise_row(self, k: int) -> np.ndarray:
        b, i = divmod(k, _BLOCK)
        if b != self._block:
            self._noise = np.hstack([ch.noise.block(b) for ch in self.channels])
            self._block = b
        return self._noise[i]

    def readings_floats(self, x, t: float) -> np.ndarray:
        """:meth:`readings` in float arithmetic (``measure_floats`` set): the same values, fewer numpy calls.

        Elementwise the same IEEE operations (``round`` and ``np.rint`` both round half to even, exactly).
        """
        k = int(math.floor(t / self.period_s + 0.5))
        assert self.measure_floats is not None
        v = self.measure_floats(x.tolist())
        if self.noisy:
            b, i = divmod(k, _BLOCK)
            if b != self._block:
                self.noise_row(k)
                self._noise_rows = self._noise.tolist()
            v = [a + n for a, n in zip(v, self._noise_rows[i])]
        return np.array([round(a * r) * h for a, r, h in zip(v, self._inv_step_list, self._step_list)])

    def readings(self, x, context, t: float) -> np.ndarray:
        """The quantised, noisy readings of every channel, concatenated (fused groups only)."""
        k = int(math.floor(t / self.period_s + 0.5))
        v = self._buffer  # reused: the caller copies the readings into the discrete state
        for ch, a, b in self.slices:
            v[a:b] = ch.measure(x, context)
        if self.noisy:
            np.add(v, self.noise_row(k), out=v)
        np.multiply(v, self.inv_step, out=v)
        np.rint(v, out=v)  # what np.round does for decimals=0 (half to even), without its Python wrapper
        return np.multiply(v, self.step, out=v)


class SensorSuite(LeafSystem):
    """Encoders, load cells and IMU of one mount (see the module docstring for the ports).

    Parameters
    ----------
    ap : the plant (:class:`antenna_drake.plant.AntennaPlant`).
    config : :class:`~antenna_drake.config.sensors.SensorsConfig`.
    errors : optional :class:`antenna_drake.control.model_error.SensorErrors`: scale factors of the encoders
        and load cells, and the legs' thermal growth the encoders do not see (None: exact).

    Input ports
    -----------
    plant_state : nq + nv, the plant's state [q, v]
    actuator_force : 6, N, the applied actuator forces (read by the load cells of locked-actuator legs)
    """

    def __init__(self, ap, config: SensorsConfig, errors=None):
        super().__init__()
        config.validate()
        self.set_name("sensors")
        self._ap = ap
        self._errors = errors
        # Encoder reading = home - offset + s_e (l - home); load cell = s_l f (errors None: the exact formulas).
        self._enc_home = np.asarray(ap.home_lengths_m, float) - (
            0.0 if errors is None else np.asarray(errors.length_offset_m, float))
        self._s_enc = 1.0 if errors is None else 1.0 + float(errors.encoder_scale)
        self._s_lc = 1.0 if errors is None else 1.0 + float(errors.load_cell_scale)
        self._config = config
        self._nq = ap.plant.num_positions()
        nq, nv = self._nq, ap.plant.num_velocities()
        self._k = float(ap.spring_stiffness_n_per_m)
        self._c = float(ap.scenario.legs.damping_n_s_per_m)
        self._state = self.DeclareVectorInputPort("plant_state", nq + nv)
        if ap.series_elastic:
            self._i_actuator = np.asarray(ap.actuator_q_index).copy()
            self._i_spring_q = np.asarray(ap.leg_q_index).copy()
            self._i_spring_v = nq + np.asarray(ap.leg_v_index)
        self._force = self.DeclareVectorInputPort("actuator_force", kin.NUM_LEGS)
        # roll, pitch, yaw of the platform, then its angular velocity (world), in the state [q, v]
        self._i_rate = np.r_[np.asarray(ap.platform_q_index)[3:], nq + np.asarray(ap.platform_v_index)[3:]]
        noise = config.noise
        # every sensor of the table (antenna_drake.control.sensor_table); the built-in ones measured here
        own = {"encoder_leg_lengths": self._measure_encoders, "load_cell_forces": self._measure_load_cells,
               "imu_attitude": self._measure_attitude, "imu_angular_velocity": self._measure_rate}
        self._sensors: dict[str, tuple[_SensorTiming, Callable[..., Any], Any, NoiseStream]] = {}
        for spec in sensors():
            st = spec.settings_in(config)
            fn = own[spec.port] if is_built_in(spec) else self._plugin_measure(spec)
            step = getattr(st, spec.resolution) if config.quantise else 0.0
            self._sensors[spec.port] = (st, fn, step, NoiseStream(config.seed, spec.stream, spec.width,
                                                                  getattr(st, spec.noise) if noise else 0.0))
        widths = sensor_ports()
        self._index = {}
        self._channels: dict[str, _Channel] = {}
        by_period: dict[float, list[_Channel]] = {}
        for name, (cfg, fn, step, stream) in self._sensors.items():
            n = widths[name]
            i = self.DeclareDiscreteState(n * int(cfg.latency_samples))
            self._index[name] = i
            if int(cfg.latency_samples) == 1:  # the state is the output: served by Drake without Python
                self.DeclareStateOutputPort(name, i)
            else:
                self.DeclareVectorOutputPort(name, n, lambda ctx, out, i=i, n=n: out.SetFromVector(
                    ctx.get_discrete_state(i).get_value()[:n]), prerequisites_of_calc={self.xd_ticket()})
            ch = _Channel(i, n, int(cfg.latency_samples), cfg.sample_period_s, fn, step, stream)
            self._channels[name] = ch
            by_period.setdefault(float(cfg.sample_period_s), []).append(ch)
        self._groups: dict[float, _ChannelGroup] = {}
        for period, chans in by_period.items():  # one event (one Python call) per sample rate
            group = self._groups[period] = _ChannelGroup(chans)
            group.measure_floats = self._float_measure(chans)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period, 0.0, lambda ctx, ds, group=group: self._update_group(ctx, ds, group))

    def _plugin_measure(self, spec) -> Callable[..., Any]:
        """The true value of a sensor outside the package: its ``measure(suite, x, context)``."""
        def measure(x, context):
            return np.asarray(spec.measure(self, x, context), float)
        return measure

    def _float_measure(self, channels):
        """measure_floats for a group of encoders and load cells of series-elastic legs (else None)."""
        fns = [ch.measure for ch in channels]
        if not self._ap.series_elastic or any(
                f != self._measure_encoders and f != self._measure_load_cells for f in fns):
            return None
        home = [float(h) for h in self._enc_home]
        i_act = [int(i) for i in self._i_actuator]
        nk, c = -self._k, self._c
        parts = [("e" if f == self._measure_encoders else "l") for f in fns]
        spring = self._ap.spring_deflection_floats

        def forces(x: list) -> list:  # = -k (spring extension) - c (its rate), the spring from nut to B_i
            d, rate = spring(x)
            return [nk * a - c * b for a, b in zip(d, rate)]
        if self._errors is not None:
            se, sl = self._s_enc, self._s_lc

            def measure_with_errors(x: list) -> list:
                out: list = []
                for part in parts:
                    if part == "e":
                        out += [h + se * x[i] for h, i in zip(home, i_act)]
                    else:
                        out += [sl * f for f in forces(x)]
                return out
            return measure_with_errors

        def measure(x: list) -> list:
            out: list = []
            for part in parts:
                if part == "e":  # = home_lengths_m + x[actuator]
                    out += [h + x[i] for h, i in zip(home, i_act)]
                else:
                    out += forces(x)
            return out
        return measure

    @property
    def config(self) -> SensorsConfig:
        return self._config

    @property
    def plant(self):
        """The plant the sensors read (:class:`antenna_drake.plant.AntennaPlant`: its state indices)."""
        return self._ap

    # -- true values ----------------------------------------------------------
    def _measure_encoders(self, x, context):
        ap = self._ap
        if not ap.series_elastic:
            lengths = ap.leg_lengths_from_q(x[: self._nq])
            if self._errors is None:
                return lengths
            return self._enc_home + self._s_enc * (lengths - ap.home_lengths_m)
        if self._errors is None:
            return ap.home_lengths_m + x[self._i_actuator]
        return self._enc_home + self._s_enc * x[self._i_actuator]

    def _measure_load_cells(self, x, context):
        if not self._ap.series_elastic:
            return self._s_lc * np.asarray(self._force.Eval(context), float)
        d, rate = self._ap.spring_deflection_one(x)  # the spring joins the nut to B_i
        return self._s_lc * (-self._k * d - self._c * rate)

    def _measure_attitude(self, x, context):
        X = x[self._ap.platform_q_index]
        return np.array([X[3], X[4]])  # R_WP^T e_z = [-sin p, sin r cos p, cos r cos p]: exactly roll, pitch

    def _measure_rate(self, x, context):
        i = self._i_rate
        return np.array(rpy_to_rotation_one(float(x[i[0]]), float(x[i[1]]), float(x[i[2]]))).reshape(3, 3).T @ x[i[3:]]

    def true_values(self, plant_state: np.ndarray, actuator_force=None, context=None) -> dict:
        """The noiseless, unquantised, undelayed readings for one plant state (for tests and initialisation)."""
        x = np.asarray(plant_state, float)
        out = {}
        for name, (_, fn, _, _) in self._sensors.items():
            if name == "load_cell_forces" and not self._ap.series_elastic:
                out[name] = np.zeros(6) if actuator_force is None else self._s_lc * np.asarray(actuator_force, float)
            else:
                out[name] = fn(x, context)
        return out

    # -- sampling ---------------------------------------------------------------
    def _reading(self, name: str, x, context, t: float) -> np.ndarray:
        return self._channels[name].reading(x, context, t)

    def _update_channels(self, context, discrete_state, channels) -> None:
        x = self._state.Eval(context)
        t = context.get_time()
        for ch in channels:
            r = ch.reading(x, context, t)
            if ch.latency > 1:  # oldest reading first: the output is the reading of latency_samples ago
                old = context.get_discrete_state(ch.index).get_value()
                r = np.concatenate([old[ch.width:], r])
            discrete_state.get_mutable_vector(ch.index).SetFromVector(r)

    def _update_group(self, context, discrete_state, group: _ChannelGroup) -> None:
        """Sample every channel of one rate (the periodic event); the same readings as :meth:`_update_channels`."""
        if not group.fused:
            self._update_channels(context, discrete_state, group.channels)
            return
        if group.measure_floats is not None:
            r = group.readings_floats(self._state.Eval(context), context.get_time())
        else:
            r = group.readings(self._state.Eval(context), context, context.get_time())
        for ch, a, b in group.slices:
            if ch.latency > 1:  # oldest reading first: the output is the reading of latency_samples ago
                old = context.get_discrete_state(ch.index).get_value()
                discrete_state.set_value(ch.index, np.concatenate([old[ch.width:], r[a:b]]))
            else:
                discrete_state.set_value(ch.index, r[a:b])  # copies, with fewer Python calls than SetFromVector

    def _update(self, context, discrete_state, name: str):
        """Sample one sensor now (the events sample every sensor of a rate at once)."""
        self._update_channels(context, discrete_state, (self._channels[name],))

    def initialize(self, context, plant_state: np.ndarray, actuator_force=None) -> None:
        """Fill every FIFO with the (quantised, noiseless) reading of ``plant_state`` (a sensor that has run)."""
        vals = self.true_values(plant_state, actuator_force)
        for name, (cfg, _, step, _) in self._sensors.items():
            r = _quantise(vals[name], step)
            context.get_mutable_discrete_state(self._index[name]).SetFromVector(
                np.tile(r, int(cfg.latency_samples)))
