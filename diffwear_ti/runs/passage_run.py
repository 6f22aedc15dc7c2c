"""The dynamics of one passage over the rail of a variant, wheel by wheel: what ``diffwear passage`` writes and
:func:`passage` returns, and the dipped-weld forces P1 and P2 read from it.

A passage is one vehicle's, at its nominal speed, load, torque and friction, over the variant's initial rail (no
wear), recorded from the start of the run-in to the end of the run-out. Its input is checked first as a run's is
(:func:`diffwear_ti.runs.preflight.preflight`), before Taichi runs.

P1 and P2 are the railway engineer's forces behind a dipped weld (Jenkins et al. 1974; the paper's reference
[6]), each read from a wheel's force against the time since its centre passed the weld centre (its position from
the weld over the speed, so that the windows hold at every speed):

- P1, the high-frequency peak right after the dip (the wheel's and the rail's masses on the contact's stiffness,
  500 Hz and more): the first local maximum of the force within :data:`P1_WINDOW_S`. Where the force has none
  there (it rises straight into P2, as under a heavy, slow wheel), there is no P1 of its own: NaN.
- P2, the lower-frequency peak after it (the unsprung mass and the rail on the track's stiffness, 30 to 90 Hz):
  the largest force within :data:`P2_WINDOW_S`, or up to the end of the records where they end sooner (the
  summary says how far it looked).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..config.study_config import Config, load_config
from ..config.variant import Variant
from ..config.vehicle import Vehicle
from ..core.errors import ParameterError
from ..engine.backend import init_taichi, taichi_settings
from ..engine.host import DynamicsEngine
from ..engine.layouts import FLAG_LOSS_OF_CONTACT
from ..study.variants import variant_geometry
from .preflight import preflight
from .sweep import single_group

P1_WINDOW_S = (0.0, 1.0e-3)
"""Where P1 is looked for: from the wheel centre's passing the weld centre to a millisecond after (half a period
of 500 Hz; on the paper's track P1 comes 0.3 ms after the weld), s."""
P2_WINDOW_S = (1.0e-3, 10.0e-3)
"""Where P2 is looked for: from the end of P1's window to 10 ms after the weld (a quarter period of 25 Hz, below
the P2 resonance of any track), s."""


@dataclass(frozen=True)
class WheelPassage:
    """One wheel's records over a passage, every ``record_every`` steps; positions from the weld centre
    (``section.weld_position_m``; negative before it)."""

    axle: int
    """the wheel's axle, numbered from 1 at the leading axle"""
    speed_m_s: float
    static_load_n: float
    x_from_weld_m: np.ndarray
    """wheel-centre position, m"""
    normal_force_n: np.ndarray
    creepage: np.ndarray
    contact_x_from_weld_m: np.ndarray
    """contact-point position X + S, m"""
    loss_of_contact: np.ndarray
    """bool: the wheel off the rail at that step"""


@dataclass(frozen=True)
class WeldForces:
    """A wheel's dipped-weld forces, N, and where its wheel centre was at each, m from the weld (P1's NaN where it
    has none); and how far after the weld P2 was looked for, s."""

    p1_n: float
    p1_x_from_weld_m: float
    p2_n: float
    p2_x_from_weld_m: float
    p2_searched_to_s: float


def weld_forces(wheel: WheelPassage) -> WeldForces:
    """P1 and P2 of one wheel (:data:`P1_WINDOW_S`, :data:`P2_WINDOW_S`; NaN where a window holds no record)."""
    t = wheel.x_from_weld_m / wheel.speed_m_s
    force = wheel.normal_force_n
    p1 = p1_x = np.nan
    inner = np.arange(1, t.size - 1)
    peaks = inner[
        (force[inner] > force[inner - 1])
        & (force[inner] >= force[inner + 1])
        & (t[inner] > P1_WINDOW_S[0])
        & (t[inner] <= P1_WINDOW_S[1])
    ]
    if peaks.size:
        p1, p1_x = float(force[peaks[0]]), float(wheel.x_from_weld_m[peaks[0]])
    window = np.flatnonzero((t > P2_WINDOW_S[0]) & (t <= P2_WINDOW_S[1]))
    if window.size == 0:
        return WeldForces(p1, p1_x, np.nan, np.nan, np.nan)
    k = window[np.argmax(force[window])]
    return WeldForces(p1, p1_x, float(force[k]), float(wheel.x_from_weld_m[k]), float(t[window[-1]]))


def chosen(items, choice, kind: str):
    """The config's vehicle or variant named ``choice`` (or ``choice`` itself, an object; None: the first)."""
    if choice is None:
        return items[0]
    if not isinstance(choice, str):
        return choice
    for item in items:
        if item.name == choice:
            return item
    raise ParameterError(
        f"--{kind}", f"no {kind} named {choice!r} (the config's: {', '.join(item.name for item in items)})"
    )


def passage_config(config: Config, vehicle=None, variant=None) -> Config:
    """The config of one passage: the one vehicle (carrying all the traffic) and the one variant."""
    vehicle = chosen(config.vehicles, vehicle, "vehicle")
    variant = chosen(config.variants, variant, "variant")
    if not isinstance(vehicle, Vehicle) or not isinstance(variant, Variant):
        raise ParameterError(
            "vehicle" if not isinstance(vehicle, Vehicle) else "variant",
            "must be a name, an object of its kind (Vehicle, Variant) or None",
        )
    return config.replace(vehicles=(dataclasses.replace(vehicle, tonnage_share=1.0),), variants=(variant,))


def check_passage(config: Config, source=None):
    """A passage's config checked as a run's is, before Taichi runs (:func:`passage_config`'s), but for the settings
    no combination of its study reads: one combination of a sweep may not read a key another does, and a passage
    reads no wear law."""
    preflight(single_group(config).groups, source, settings_read=False)


def wheel_passages(records, vehicle: Vehicle, weld_m: float) -> list:
    """:class:`WheelPassage` of each wheel from its records: one dict of ``layouts.RECORD`` channels per wheel,
    leading first (what :func:`diffwear_ti.contact.bogie_reference.run_reference_bogie` returns too); ``weld_m``
    the weld centre in model coordinates. Records never written (NaN) are left out."""
    wheels = []
    for axle, record in enumerate(records, start=1):
        kept = np.isfinite(record["x_wheel_m"])
        flags = record["flags"][kept].astype(np.int64)
        wheels.append(
            WheelPassage(
                axle=axle,
                speed_m_s=vehicle.speed_m_s,
                static_load_n=vehicle.static_wheel_load_n,
                x_from_weld_m=record["x_wheel_m"][kept] - weld_m,
                normal_force_n=record["normal_force_n"][kept],
                creepage=record["creepage"][kept],
                contact_x_from_weld_m=record["x_contact_m"][kept] - weld_m,
                loss_of_contact=(flags & FLAG_LOSS_OF_CONTACT) != 0,
            )
        )
    return wheels


def passage_member(config: Config):
    """(engine, members, rows): the :class:`DynamicsEngine` of a checked :func:`passage_config` and its one
    member (all the vehicle's wheels) on the variant's initial rail (Taichi initialised)."""
    engine = DynamicsEngine(config)
    section = engine.section
    profile = variant_geometry(config.variants[0], config, section.section_x() - section.start_m)
    members, rows = engine.build([(config.vehicles[0], profile, None)])
    return engine, members, rows


def run_passage(config: Config, record_every: int = 1) -> list:
    """The passage of a checked :func:`passage_config`, on the Taichi engine (initialised): one
    :class:`WheelPassage` per wheel, leading first."""
    engine, members, rows = passage_member(config)
    records = engine.run(members, rows, record_every=record_every, record=True, share_run_in=False).records
    return wheel_passages(member_records(records), config.vehicles[0], engine.section.weld_m)


def member_records(records, member: int = 0) -> list:
    """One dict of ``layouts.RECORD`` channels per wheel of the engine's ``member``, leading first: the engine's
    records are members x records for one wheel, members x wheels x records for several (engine.host.per_wheel)."""
    own = {name: values[member] for name, values in records.items()}
    if next(iter(own.values())).ndim == 1:
        return [own]
    return [{name: values[k] for name, values in own.items()} for k in range(next(iter(own.values())).shape[0])]


def passage(config, vehicle=None, variant=None, *, record_every=1, arch="cpu", threads=None) -> list:
    """The dynamics of one passage: one :class:`WheelPassage` per wheel, leading first.

    config: a :class:`Config` or a config file's path; vehicle, variant: a name, the object, or None (the config's
    first). record_every: record every n-th time step. Checked first as a run is (a bad value raises
    :class:`ParameterError` naming the key); Taichi is initialised here if it is not yet (``arch``, ``threads``)."""
    if not isinstance(config, Config):
        config = load_config(config)
    if not isinstance(record_every, int) or isinstance(record_every, bool) or record_every < 1:
        raise ParameterError("record_every", f"must be a positive integer, got {record_every!r}")
    one = passage_config(config, vehicle, variant)
    check_passage(one)
    if taichi_settings() is None:
        init_taichi(arch, threads=threads)
    return run_passage(one, record_every)
