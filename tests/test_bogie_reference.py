"""The float64 reference of several wheels on one track against the single-wheel reference, closed forms and an
explicit integrator (NumPy only: no Taichi)."""

import dataclasses

import numpy as np
import pytest
from explicit_bogie import run_explicit_bogie, stable_step_s

from diffwear_ti.contact import bogie_reference as br
from diffwear_ti.contact.reference import run_reference_passage
from diffwear_ti.engine import bogie_vehicle as bv
from diffwear_ti.engine.layouts import MEMBER
from diffwear_ti.engine.member_rows import member_parameters
from diffwear_ti.engine.section_grid import SectionGeometry, contact_row
from diffwear_ti.engine.track import TrackModel, winkler_beta_1_m
from diffwear_ti.physics import profiles

FRAME = bv.BogieFrame(
    frame_mass_kg=2600.0, pitch_inertia_kg_m2=1400.0, primary_stiffness_n_m=1.2e6, primary_damping_n_s_m=1.0e4
)
"""Half a typical passenger bogie frame on its primary suspension (the values of the vehicle's defaults)."""


class Case:
    """A track, a section, a wheel's contact row on a profile, and its member row, NumPy only."""

    def __init__(self, config, vehicle_name="passenger_loco", dip_rad=0.0, **numerics):
        if numerics:
            config = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, **numerics))
        self.config, self.vehicle = config, config.vehicle(vehicle_name)
        self.track = TrackModel(config.rail, config.track, config.numerics)
        self.section = SectionGeometry.from_config(config, self.track.length_m)
        x = self.section.section_x()
        profile = np.zeros(x.size) if dip_rad == 0.0 else profiles.dipped_weld(x, self.section.weld_m, dip_rad, 0.5)
        self.row = contact_row(profile, config, self.vehicle, self.section)
        self.dt_s = config.numerics.time_step_s
        self.member = member_parameters(config, self.vehicle, self.section, self.dt_s, 0)

    def member_over(self, before_weld_m, after_weld_m, speed_m_s=None):
        """The member, its leading wheel from ``before_weld_m`` before the weld to ``after_weld_m`` past it."""
        member = self.member.copy()
        if speed_m_s is not None:
            member[MEMBER.speed_m_s] = speed_m_s
        member[MEMBER.start_x_m] = self.section.weld_m - before_weld_m
        member[MEMBER.n_steps] = round((before_weld_m + after_weld_m) / (member[MEMBER.speed_m_s] * self.dt_s))
        return member

    def bogie(self, member, offsets_m, frame=None, **kwargs):
        return br.run_reference_bogie(
            self.track,
            member,
            self.row,
            self.section.row_x0_m,
            self.section.grid_spacing_m,
            self.dt_s,
            offsets_m,
            frame,
            **kwargs,
        )

    def single(self, member, **kwargs):
        return run_reference_passage(
            self.track, member, self.row, self.section.row_x0_m, self.section.grid_spacing_m, self.dt_s, **kwargs
        )


@pytest.fixture(scope="module")
def dipped(paper):
    return Case(paper, dip_rad=0.01)


def dynamic_rms(a, b, base):
    """RMS of a - b over the RMS of b - base: 1 % is 1 % of the force's variation."""
    return np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean((b - base) ** 2))


def test_one_wheel_is_the_single_wheel_reference_bit_for_bit(dipped):
    member = dipped.member_over(0.4, 0.4)
    single = dipped.single(member)
    (wheel,) = dipped.bogie(member, [0.0])
    for name, values in single.items():
        assert np.array_equal(wheel[name], values), name


def test_static_bogie_is_the_superposition_of_its_wheels(paper):
    """The linear track's static deflection under every wheel is the sum of each wheel's alone (exact), and the
    second wheel's share is the Winkler beam's e^(-beta s)(cos beta s + sin beta s) to the discrete supports'
    accuracy."""
    case = Case(paper)
    member = case.member_over(0.4, 0.0)
    spacing = 2.5
    passage = br.BogieReferencePassage(
        case.track,
        member,
        case.row,
        case.section.row_x0_m,
        case.section.grid_spacing_m,
        case.dt_s,
        [0.0, spacing],
        None,
        np.ones(2, dtype=bool),
        1,
        1,
    )
    p0 = member[MEMBER.static_load_n]
    alone = [case.track.static_deflection(x, p0) for x in passage.x_c]
    for j, x in enumerate(passage.x_c):
        own = case.track.rail_deflection(alone[j], x)
        other = case.track.rail_deflection(alone[1 - j], x)
        assert passage.w_rail[j] == pytest.approx(own + other, rel=1e-12)
        beta = winkler_beta_1_m(paper.rail.bending_stiffness_n_m2, case.track.foundation_modulus_n_m2())
        winkler_share = np.exp(-beta * spacing) * (np.cos(beta * spacing) + np.sin(beta * spacing))
        assert other / own == pytest.approx(winkler_share, abs=0.005)


@pytest.mark.parametrize("frame", [None, FRAME], ids=["independent", "bogie"])
def test_a_standing_bogie_stays_in_static_equilibrium(paper, frame):
    """Three wheels 1.8 m apart barely moving on a flat rail: the middle wheel's rail deflects more than the outer
    ones', yet every contact carries P0 and keeps it: the start is the whole bogie's static equilibrium."""
    case = Case(paper)
    member = case.member_over(0.4, 1e-6, speed_m_s=1e-3)
    member[MEMBER.n_steps] = 400
    wheels = case.bogie(member, bv.axle_offsets_m(3, 1.8), frame, driven=np.zeros(3, dtype=bool), n_steps=400)
    p0 = member[MEMBER.static_load_n]
    deflections = [w["rail_deflection_m"][0] for w in wheels]
    assert deflections[1] > max(deflections[0], deflections[2]) * (1 + 1e-4)
    for wheel in wheels:
        assert np.max(np.abs(wheel["normal_force_n"] - p0)) < 1e-6 * p0


def test_wheels_far_apart_each_see_the_single_wheel(paper):
    """Two wheels on an 80-bay track, one of them over a 10 mrad dip, the other on the flat rail: the wheel on the
    dip sees its own waves come back from the other wheel (2 % of P0 at 6 m), less the further apart they are;
    20 m apart each wheel's force is the single wheel's to 3e-4 P0, the leading's and the trailing's alike (what is
    left are those waves, which fall by about e^-0.3 per metre)."""
    case = Case(paper, dip_rad=0.01, model_bays=80)
    member = case.member_over(0.3, 0.3)
    steps = int(member[MEMBER.n_steps])
    p0 = member[MEMBER.static_load_n]
    single = case.single(member)["normal_force_n"]

    def lead_change(spacing):
        lead = case.bogie(member, [0.0, spacing], n_steps=steps)[0]["normal_force_n"]
        return np.max(np.abs(lead - single)) / p0

    near, far = lead_change(6.0), lead_change(20.0)
    assert near > 0.01
    assert far < 3e-4 and far < 0.02 * near
    ahead = member.copy()
    ahead[MEMBER.start_x_m] += 20.0  # the trailing wheel now runs where the single wheel ran
    trailing = case.bogie(ahead, [0.0, 20.0], n_steps=steps)[1]["normal_force_n"]
    assert np.max(np.abs(trailing - single)) < 3e-4 * p0


def test_implicit_bogie_matches_an_explicit_integrator_over_a_dip(paper):
    """A two-axle bogie frame, its leading wheel over a 10 mrad dip: the implicit reference at the engine's step
    against leapfrog just inside the track's stable step (measured: 0.2 % of the force's variation apart, the
    implicit step's own error; the rail of 4 elements a bay keeps that step, 2.7e-6 s, affordable)."""
    case = Case(paper, dip_rad=0.01, elements_per_bay=4)
    member = case.member_over(0.15, 0.3)
    offsets, steps = [0.0, 1.8], int(member[MEMBER.n_steps])
    implicit = case.bogie(member, offsets, FRAME, driven=np.zeros(2, dtype=bool), n_steps=steps)
    ratio = int(np.ceil(case.dt_s / (0.9 * stable_step_s(case.track))))
    forces, _ = run_explicit_bogie(
        case.track,
        member,
        case.row,
        case.section.row_x0_m,
        case.section.grid_spacing_m,
        case.dt_s / ratio,
        offsets,
        FRAME,
        steps * ratio,
        ratio,
    )
    p0 = member[MEMBER.static_load_n]
    lead = implicit[0]["normal_force_n"]
    assert lead.max() > 1.5 * p0  # the dip's P1 is there to be compared
    assert dynamic_rms(lead, forces[0], p0) < 0.01
    assert np.max(np.abs(implicit[1]["normal_force_n"] - forces[1])) < 0.01 * (lead.max() - p0)


@pytest.mark.parametrize("seed", range(5))
def test_contact_forces_solve_every_wheel_together(seed):
    """K = 2, 3 with coupled compliances and some wheels out of contact: every wheel's Hertz law holds at the
    solution (to rounding), a wheel without contact has N = 0 and a non-positive approach."""
    rng = np.random.default_rng(seed)
    k = 2 + seed % 2
    coupling = rng.normal(size=(k, k)) * 2e-10
    compliance = np.diag(rng.uniform(5e-9, 2e-8, k)) + 0.5 * (coupling + coupling.T)
    hertz = rng.uniform(0.8e11, 1.2e11, k)
    delta_free = rng.uniform(-1e-4, 1e-3, k)
    forces = bv.solve_contact_forces(delta_free, compliance, hertz, np.zeros(k))
    approach = delta_free - compliance @ forces
    assert np.all(forces >= 0.0)
    assert np.allclose(forces, hertz * np.maximum(approach, 0.0) ** 1.5, rtol=1e-12, atol=1e-9)
    assert np.all(approach[forces == 0.0] <= 0.0)
