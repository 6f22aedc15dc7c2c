"""A passage as a row of the member table: its static patch and steady creepage, its steps, its start, the explicit
rotation's stable step, and the members dealt to threads in bins of equal work."""

from dataclasses import dataclass

import numpy as np

from ..config.bounds import ROTATION_LOAD_FACTOR
from ..config.study_config import Config
from ..config.vehicle import Vehicle
from ..core.errors import ParameterError
from ..physics import hertz
from ..physics.static_contact import static_patch, steady_creepage
from .bogie_vehicle import BogieFrame
from .layouts import MEMBER, TRACTION_CODES
from .section_grid import SectionGeometry


def thread_bins(work, n_bins: int):
    """Members dealt to ``n_bins`` bins of nearly equal work, for a kernel whose parallel loop runs over bins and
    each bin's members in turn (dynamics: one bin per CPU thread, one member per bin on a GPU).

    work: per member, e.g. its time steps. Longest first, each member goes to the least loaded bin (the lowest
    bin on a tie), so the largest bin exceeds the mean by less than the longest member. Returns (order, bins):
    bin b holds ``order[bins[b]:bins[b + 1]]``, in ascending member index. Deterministic in ``work``; the
    member's result does not depend on its bin."""
    work = np.asarray(work, dtype=np.float64)
    if work.ndim != 1 or not np.all(np.isfinite(work)) or np.any(work < 0):
        raise ValueError("work: needs one finite value >= 0 per member")
    if not isinstance(n_bins, (int, np.integer)) or n_bins < 1:
        raise ValueError(f"n_bins: must be a positive integer, got {n_bins!r}")
    n_bins = int(min(n_bins, max(len(work), 1)))
    if n_bins == len(work):  # one member a bin (GPU threads): longest first, so a warp's members end together
        return np.argsort(-work, kind="stable").astype(np.int32), np.arange(n_bins + 1, dtype=np.int32)
    load = np.zeros(n_bins)
    owner = np.empty(len(work), dtype=np.int64)
    for m in np.argsort(-work, kind="stable"):
        b = int(np.argmin(load))
        owner[m] = b
        load[b] += work[m]
    order = np.lexsort((np.arange(len(work)), owner)).astype(np.int32)
    bins = np.searchsorted(owner[order], np.arange(n_bins + 1)).astype(np.int32)
    return order, bins


@dataclass(frozen=True)
class AxleLayout:
    """A vehicle's wheels on one rail: how many (1-3, leading first), their spacing (m), the suspension
    ("bogie": half a frame on primary springs; "independent": each wheel on its constant share of the load) and
    the driven axles (1-based; their wheels run in the traction mode, the others roll free)."""

    axles: int = 1
    axle_spacing_m: float = 2.5
    suspension: str = "bogie"
    driven_axles: tuple = ()
    frame: object = None
    """the frame's bogie_vehicle.BogieFrame (half a frame, per rail) where the suspension is "bogie"."""

    @property
    def driven_mask(self) -> int:
        """Bit k set where wheel k (0-based, leading first) is driven."""
        return sum(1 << (axle - 1) for axle in self.driven_axles)

    def offsets_m(self):
        """Each wheel's distance behind the leading wheel, m."""
        return self.axle_spacing_m * np.arange(self.axles, dtype=np.float64)


def axle_layout(vehicle: Vehicle) -> AxleLayout:
    """The vehicle's :class:`AxleLayout` from its bogie keys (``axles``, ``axle_spacing_m``, ``suspension``, the
    frame's and ``driven_axles``; their defaults and checks are the config's, config.vehicle.Vehicle)."""
    frame = None
    if vehicle.suspension == "bogie" and vehicle.axles > 1:
        frame = BogieFrame(
            frame_mass_kg=vehicle.bogie_frame_mass_kg,
            pitch_inertia_kg_m2=vehicle.bogie_pitch_inertia_kg_m2,
            primary_stiffness_n_m=vehicle.primary_stiffness_n_m,
            primary_damping_n_s_m=vehicle.primary_damping_n_s_m,
        )
    return AxleLayout(
        axles=vehicle.axles,
        axle_spacing_m=vehicle.axle_spacing_m,
        suspension=vehicle.suspension,
        frame=frame,
        driven_axles=vehicle.driven_axle_numbers,
    )


def one_wheel_model(non_hertzian: bool, track_model: str):
    """(key, reason) of a model that runs one wheel on the rail only, which several axles cannot use; None where
    both the contact model and the track model run several."""
    if non_hertzian:
        return "contact.model", "'non_hertzian' runs one wheel on the rail; several axles need 'hertz'"
    if track_model != "beam":
        return "numerics.track_model", f"'{track_model}' moves with one wheel; several axles need 'beam'"
    return None


def passage_steps(section: SectionGeometry, speed_m_s: float, dt_s: float, run_in_m: float) -> int:
    """Time steps from ``run_in_m`` before the section to the end of its run-out."""
    return int(np.ceil((section.path_end_m - (section.start_m - run_in_m)) / (speed_m_s * dt_s)))


def member_parameters(
    config: Config,
    vehicle: Vehicle,
    section: SectionGeometry,
    dt_s: float,
    row_index: int,
    friction_coefficient=None,
    variant_index: int = 0,
    run_in_m=None,
):
    """One row of the member table (``MEMBER``), starting ``run_in_m`` (default the section's run-in)
    before the wear section in static equilibrium at the vehicle's steady creepage."""
    mu = config.contact.friction_coefficient if friction_coefficient is None else friction_coefficient
    run_in_m = section.run_in_m if run_in_m is None else run_in_m
    v = vehicle.speed_m_s
    xi0 = steady_creepage(config, vehicle, mu) if vehicle.traction_mode != "free_wheel" else 0.0
    if vehicle.traction_mode == "constant_creepage":
        xi_fixed = vehicle.creepage if vehicle.creepage != 0.0 else xi0
    elif vehicle.traction_mode == "free_wheel":
        xi_fixed = vehicle.creepage
    else:
        xi_fixed = xi0
    omega0 = v * (1.0 + xi_fixed) / vehicle.wheel_radius_m
    layout = axle_layout(vehicle)
    row = MEMBER.pack(
        speed_m_s=v,
        wheel_mass_kg=vehicle.wheel_mass_kg,
        static_load_n=vehicle.static_wheel_load_n,
        wheel_radius_m=vehicle.wheel_radius_m,
        wheel_inertia_kg_m2=vehicle.wheel_inertia_kg_m2,
        tractive_torque_n_m=vehicle.tractive_torque_n_m,
        traction_mode=TRACTION_CODES[vehicle.traction_mode],
        creepage=xi_fixed,
        friction_coefficient=mu,
        start_x_m=section.start_m - run_in_m,
        n_steps=passage_steps(section, v, dt_s, run_in_m),
        row=row_index,
        omega0_rad_s=omega0,
        power_w=vehicle.tractive_torque_n_m * omega0,
        variant=variant_index,
        first_step=0,
        axles=1,
        axle_spacing_m=0.0,
        driven_axle_mask=1,
        framed=0.0,
        frame_mass_kg=0.0,
        frame_pitch_inertia_kg_m2=0.0,
        primary_stiffness_n_m=0.0,
        primary_damping_n_s_m=0.0,
    )
    return with_axles(row, layout, dt_s) if layout.axles > 1 else row


def with_axles(member, layout: AxleLayout, dt_s: float):
    """A single wheel's member row (``MEMBER``) as the bogie of ``layout``, its start the leading wheel's: its
    wheels, their spacing, the driven ones, and the steps that bring the last wheel as far as the leading one
    went."""
    out = np.array(member, dtype=np.float64)
    out[MEMBER.axles] = layout.axles
    out[MEMBER.axle_spacing_m] = layout.axle_spacing_m
    out[MEMBER.driven_axle_mask] = layout.driven_mask
    out[MEMBER.n_steps] += np.ceil(layout.offsets_m()[-1] / (out[MEMBER.speed_m_s] * dt_s) - 1e-9)
    if layout.frame is not None:
        out[MEMBER.framed] = 1.0
        out[MEMBER.frame_mass_kg] = layout.frame.frame_mass_kg
        out[MEMBER.frame_pitch_inertia_kg_m2] = layout.frame.pitch_inertia_kg_m2
        out[MEMBER.primary_stiffness_n_m] = layout.frame.primary_stiffness_n_m
        out[MEMBER.primary_damping_n_s_m] = layout.frame.primary_damping_n_s_m
    return out


def rotation_stable_step_s(config: Config, vehicle: Vehicle, load_factor=ROTATION_LOAD_FACTOR) -> float:
    """Largest stable step of the explicit rotational equation, s.

    Linearised: d(xi)/dt = -(R^2 k_xi / (J V)) xi with k_xi = G a b C11 the creep stiffness
    (the Carter slope at xi = 0). Forward Euler is stable for dt < 2 J V / (R^2 k_xi); k_xi is
    taken at ``load_factor`` times the static load (a b grows as N^(2/3)) to cover dynamic peaks.
    """
    patch = static_patch(config, vehicle)
    rail = config.rail
    c11 = float(hertz.kalker_c11(patch["a_m"] / patch["b_m"], rail.poisson_ratio))
    k_xi = rail.shear_modulus_pa * patch["a_m"] * patch["b_m"] * c11 * load_factor ** (2.0 / 3.0)
    return 2.0 * vehicle.wheel_inertia_kg_m2 * vehicle.speed_m_s / (vehicle.wheel_radius_m**2 * k_xi)


def check_stable_step(config: Config, vehicle: Vehicle, where: str, source=None):
    """Refuses ``numerics.time_step_s`` beyond the explicit rotational equation's stable bound for a vehicle
    whose wheel rotates by its torque or power (``where`` names the vehicle in the message)."""
    if vehicle.traction_mode in ("constant_torque", "constant_power"):
        bound = rotation_stable_step_s(config, vehicle)
        step = config.numerics.time_step_s
        if step > bound:
            raise ParameterError(
                "numerics.time_step_s",
                f"{step:g} s exceeds the stable bound {bound:.3g} s of the explicit rotational equation for {where}",
                source,
            )


def run_in_store_step(member, row_x0_m: float, dt_s: float) -> int:
    """The last step whose wheel position lies at or before the contact row's first point.

    Up to it the wheel sees the rail beyond the section (flat, at the level of the section's first
    point), so every passage of the same wheel, speed, load and traction has the same state there
    but for that level: the shared run-in stops here, and the section's passage starts here.
    """
    travel = member[MEMBER.speed_m_s] * dt_s
    return max(0, int(np.floor((row_x0_m - member[MEMBER.start_x_m]) / travel * (1.0 - 1e-12))))
