"""The bounds of the model's validity, each defined once: the config's checks, the checks before a run
(:mod:`diffwear_ti.runs.preflight`) and the engine's own refusals all read them from here."""

import numpy as np

FRICTION_COEFFICIENT_MAX = 0.6
"""The largest friction coefficient, -: the last row of the plasticity limit tables
(:mod:`diffwear_ti.physics.plasticity`, tabulated over 0 <= mu <= this), beyond dry wheel-rail contact."""

MAX_WHEEL_LOAD_N = 300e3
"""The largest static wheel load the linear track model is used for, N (a 30 t axle: heavy haul)."""

MONTE_CARLO_SIGMAS = 3.0
"""Drawn traffic is truncated at this many standard deviations either side of the nominal values; the checks
before a run test the vehicles at the corners of that range."""

FILTER_CUTOFF_MAX_SECTION_FRACTION = 0.5
"""The contact filter's cut-off must be shorter than this fraction of the section, else it removes every
differential wear the section can show."""

ROTATION_LOAD_FACTOR = 3.0
"""The explicit rotational equation's stable step is taken at this many times the static load (the creep
stiffness grows as N^(2/3)), to cover dynamic peaks."""

MAX_WEAR_STEPS = 100_000
"""Most wear steps a run may take (each is a launch and a checkpoint): 500 MGT at 0.005 MGT per step."""

TRAVERSE_MIN_CELLS = 5
"""A measured hardness traverse spans at least this many cells of the rail grid (a shorter one is most likely in
metres where mm were meant)."""

CONTACT_HALF_LENGTH_MIN_CELLS = 5
"""Each vehicle's nominal contact half-length a0 spans at least this many cells of the rail grid: the contact row's
least-squares curvature over the patch and the wear's spread over its slip zone need the patch resolved (a
coarser grid is most likely in mm where m were meant: 0.2 for the default 2e-4)."""

HEIGHT_RMS_PLAUSIBLE_M = (1e-7, 5e-3)
"""A measured rail profile's rms about its least-squares line lies between 0.1 um and 5 mm: outside, its heights are
in another unit (m or um where mm were meant)."""

HARDNESS_RANGE_HV = (150.0, 600.0)
"""Hardness a rail traverse may read, HV: from soft weld metal to bainitic and head-hardened grades (outside it,
a reading in another unit or a scaled column)."""

TRAVERSE_END_TOLERANCE = 0.1
"""A traverse's ends are held along the rest of the section: an end more than this fraction away from
``rail.hardness_hv`` draws a warning (the parent rail is not what the config says, or the traverse is short)."""

INT32_MAX = 2**31 - 1
"""Counts the kernels hold in 32-bit integers (time steps, member wear-row offsets) stay below this."""

SLEEPER_PASSING_CUTOFF_FACTOR = 20.0
"""The track's modal cut-off lies at least this many times above the sleeper-passing frequency V / spacing (the
modes must carry the harmonics of the sleeper-passing force)."""


def beyond_wheel_load(load_n, max_load_n=MAX_WHEEL_LOAD_N):
    """Where a static wheel load (N; any shape) is not in (0, max_load_n], the range the linear track is for."""
    load = np.asarray(load_n, dtype=np.float64)
    return ~((load > 0.0) & (load <= max_load_n))  # NaN too


def beyond_modal_cutoff(speed_m_s, sleeper_spacing_m, cutoff_hz):
    """Where a speed (m/s; any shape) puts the sleeper-passing frequency above 1/SLEEPER_PASSING_CUTOFF_FACTOR of the
    track's modal cut-off (Hz)."""
    return ~(SLEEPER_PASSING_CUTOFF_FACTOR * np.asarray(speed_m_s, dtype=np.float64) / sleeper_spacing_m <= cutoff_hz)


def beyond_friction_tables(friction_coefficient, mu_max=FRICTION_COEFFICIENT_MAX):
    """Where a friction coefficient (any shape) is not in (0, mu_max], the plasticity limit tables' range."""
    mu = np.asarray(friction_coefficient, dtype=np.float64)
    return ~((mu > 0.0) & (mu <= mu_max))  # NaN too


TRACK_END_CLEARANCE_BAYS = 3.0
"""Every wheel of a passage stays this many sleeper bays clear of the track model's ends: the room in which the
rail's response to a wheel decays before the model's free ends."""

MIN_AXLE_SPACING_CONTACT_LENGTHS = 2.0
"""Neighbouring axles of a bogie are at least this many static Hertz contact lengths (2 a) apart: closer, the two
patches would overlap on the rail's grid and the wheels would no longer be two."""


def longest_axle_spacing_m(axles, path_start_m, path_end_m, track_length_m, sleeper_spacing_m):
    """The longest axle spacing, m, at which every wheel of a bogie of ``axles`` stays clear of the track model's
    ends over a passage: the leading wheel runs the passage's path (from the run-in's start ``path_start_m`` to the
    run-out's end ``path_end_m``, model coordinates) and each trailing wheel the same path behind it, so the last
    wheel starts (axles - 1) spacings before the path's start and the leading wheel ends as far beyond its end
    (inf for one axle)."""
    if axles <= 1:
        return np.inf
    clearance = TRACK_END_CLEARANCE_BAYS * sleeper_spacing_m
    room = min(path_start_m - clearance, track_length_m - clearance - path_end_m)
    return room / (axles - 1)


def track_holds(leading_start_m, leading_end_m, axles, axle_spacing_m, track_length_m, sleeper_spacing_m):
    """Where a passage whose leading wheel runs from ``leading_start_m`` to ``leading_end_m`` (any shape), its
    last wheel ``(axles - 1) axle_spacing_m`` behind, stays TRACK_END_CLEARANCE_BAYS sleeper spacings clear of the
    track model's ends: the engine's check of a launch, of which :func:`longest_axle_spacing_m` is the bound on the
    spacing."""
    margin = TRACK_END_CLEARANCE_BAYS * sleeper_spacing_m
    last_start = np.asarray(leading_start_m) - (np.asarray(axles) - 1) * np.asarray(axle_spacing_m)
    return (last_start >= margin) & (np.asarray(leading_end_m) <= track_length_m - margin)


def passage_out_of_bounds(
    static_load_n,
    speed_m_s,
    friction_coefficient,
    sleeper_spacing_m,
    cutoff_hz,
    max_load_n=MAX_WHEEL_LOAD_N,
    mu_max=FRICTION_COEFFICIENT_MAX,
):
    """The first bound of the model's validity that a passage's values (any shape each) break, as (quantity,
    reason): quantity "friction_coefficient", "static_wheel_load" or "speed", reason the phrase that says which
    range and why; None where every value lies inside. The checks before a run and the engine's both word their
    refusal from it."""
    if np.any(beyond_friction_tables(friction_coefficient, mu_max)):
        return "friction_coefficient", f"lies outside (0, {mu_max:g}], the range of the plasticity limit tables"
    if np.any(beyond_wheel_load(static_load_n, max_load_n)):
        return "static_wheel_load", (
            f"lies outside (0, {max_load_n / 1e3:.0f}] kN, the loads the linear track model is for"
        )
    if np.any(beyond_modal_cutoff(speed_m_s, sleeper_spacing_m, cutoff_hz)):
        return "speed", (
            f"puts the sleeper-passing frequency above 1/{SLEEPER_PASSING_CUTOFF_FACTOR:g} of the "
            f"{cutoff_hz:g} Hz modal cut-off (numerics.modal_cutoff_hz) the track is built for"
        )
    return None
