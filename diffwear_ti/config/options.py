"""The model's options, declared once: the choices of which model runs, kept apart from the numbers it runs on.

An option stands in the TOML where it always has (``contact.model`` in ``[contact]``, ``wear.law`` in
``[wear]``, ...), so every config keeps loading; its group's field is made here (:func:`option_field`). From
this one declaration come:

- the groups' checks and the key tables (every choice listed; :mod:`diffwear_ti.config.keys`);
- which variants may share one compiled kernel and its launches (``ENGINE`` options, and the value groups
  :data:`SHARED_GROUPS`; :mod:`diffwear_ti.config.sharing`);
- the kernel's compile-time switches (:func:`kernel_switches`, the names of the fields of
  :class:`diffwear_ti.engine.state.KernelSwitches`; :mod:`diffwear_ti.engine.launch`).

Where an option acts: ``ENGINE`` (the track model, the compiled kernel: one value per launch), ``ROW`` (a
contact row carries it: per variant and vehicle, at run time), ``MEMBER`` (a passage carries it: per vehicle,
at run time), ``LOOP`` (the wear loop between launches).
"""

from __future__ import annotations

from dataclasses import dataclass

from .spec import param

ENGINE, ROW, MEMBER, LOOP = "engine", "row", "member", "loop"


@dataclass(frozen=True)
class Option:
    """One model choice: its key (``group.name``), its allowed values, the default, what each means, where it
    acts, and, for a compiled switch, the switch's name and the value that turns it on (True for a yes/no)."""

    key: str
    choices: tuple
    default: object
    doc: str
    acts: str
    switch: str = ""
    switch_on: object = True

    @property
    def group(self) -> str:
        return self.key.split(".")[0]

    @property
    def name(self) -> str:
        return self.key.split(".")[1]


OPTIONS = (
    Option(
        "track.rail_beam",
        ("euler_bernoulli", "timoshenko"),
        "euler_bernoulli",
        "beam theory of the rail: 'euler_bernoulli' (the paper's) or 'timoshenko' (shear and rotary inertia, "
        "rail.shear_coefficient)",
        ENGINE,
    ),
    Option(
        "numerics.track_model",
        ("beam", "co_running"),
        "beam",
        "track model: 'beam' (discretely supported rail, modal) or 'co_running' (two masses tuned to the "
        "beam's receptance, faster, no sleeper passing)",
        ENGINE,
    ),
    Option(
        "contact.model",
        ("hertz", "non_hertzian"),
        "hertz",
        "normal contact: 'hertz' (the paper's: a Hertz spring at the rigid wheel's envelope, the rail's "
        "curvature over the contact length) or 'non_hertzian' (the equivalent ellipse of Barber's maximum-load "
        "theorem on the actual profile at every step: roughness averaged over the patch as the elastic "
        "half-space does)",
        ENGINE,
        "non_hertzian",
        "non_hertzian",
    ),
    Option(
        "contact.pressure",
        ("ellipse", "resolved"),
        "ellipse",
        "the pressure under the patch: 'ellipse' (the patch's own, p0 sqrt(1 - xi^2)) or 'resolved' (with "
        "contact.model 'non_hertzian': the ellipse's plus the elastic half-space's response to the profile's "
        "relief within the patch, for the plasticity verdicts and the wear)",
        ENGINE,
        "resolved_pressure",
        "resolved",
    ),
    Option(
        "contact.cx_mode",
        ("kalker", "carter"),
        "kalker",
        "slip-zone coefficient c_x: 'kalker' (strip theory matched to C11) or 'carter' (c_x = 1)",
        ROW,
    ),
    Option(
        "vehicle.traction_mode",
        ("constant_torque", "constant_power", "constant_creepage", "free_wheel"),
        "constant_torque",
        "traction mode",
        MEMBER,
    ),
    Option(
        "vehicle.suspension",
        ("bogie", "independent"),
        "bogie",
        "how the wheels of a bogie (axles > 1) carry the load: 'bogie' (half a frame in bounce and pitch on one "
        "primary spring and damper per wheel, the sprung mass a constant force on it) or 'independent' (each "
        "wheel its constant share of the load, the wheels coupled only through the rail); with one axle the "
        "wheel carries its constant load whatever this says",
        MEMBER,
    ),
    Option(
        "wear.law",
        ("archard", "frictional_work"),
        "archard",
        "wear law: 'archard' (with Jendel's map) or 'frictional_work'",
        ENGINE,
        "frictional_work",
        "frictional_work",
    ),
    Option(
        "wear.placement",
        ("distributed", "contact_point"),
        "distributed",
        "where a step's wear lands: 'distributed' over the slip zone, or 'contact_point' (the paper's Figure 11d)",
        ENGINE,
        "at_contact_point",
        "contact_point",
    ),
    Option(
        "wear.geometric_shift",
        (True, False),
        True,
        "place wear at the shifted contact point X + S (false: under the wheel centre, the paper's Figure 11c)",
        ENGINE,
        "geometric_shift",
    ),
    Option(
        "wear.contact_filter",
        (True, False),
        True,
        "low-pass each vehicle type's wear increment below its nominal contact length",
        LOOP,
    ),
    Option(
        "study.step_mode",
        ("fixed_mgt", "max_depth"),
        "fixed_mgt",
        "wear step: 'fixed_mgt' (numerics.wear_step_mgt) or 'max_depth' (the step whose largest wear depth is "
        "max_step_depth_m, at most numerics.wear_step_mgt)",
        LOOP,
    ),
    Option(
        "fatigue.enabled",
        (True, False),
        False,
        "rolling contact fatigue beside the wear: per wear step the T-gamma damage and the surface fatigue index "
        "at every point of the section, and the wear-truncated crack-initiation index (false: not computed, the "
        "kernel compiled without it)",
        ENGINE,
        "fatigue",
    ),
)
BY_KEY = {o.key: o for o in OPTIONS}

SHARED_GROUPS = ("track", "section", "wear", "numerics", "study", "plasticity", "fatigue")
"""Value groups the variants of one kernel launch share whole: the track model, the grid, the wear law, the
numerics, the plasticity law and the fatigue laws are built once per engine. (Of ``[rail]``, the hardness and
the crown radius travel per variant; of ``[contact]``, the friction per passage and c_x per contact row.)"""

RAIL_KEYS_PER_VARIANT = ("hardness_hv", "crown_radius_m", "grade")
WEAR_KEYS_PER_VARIANT = ("coefficient_scale", "hardness_exponent")
"""Of ``[wear]``, what each variant of a launch may have of its own: both act through the variant's factor on
the wear coefficient along the section (study.variants.variant_wear_scale), not through the compiled law."""
"""Of ``[rail]``, what each variant of a launch may have of its own (the rest, the rail's elastic data, builds
the track; the grade only names the hardness)."""


def option_field(key: str):
    """The dataclass field of option ``key`` in its group: its default, its choices, its documentation."""
    option = BY_KEY[key]
    return param(option.doc, "choice", default=option.default, choices=option.choices, option=option.acts)


def value(config, option: Option):
    """The value of an option of a config's groups (a vehicle's option is each passage's, never an engine's)."""
    return getattr(getattr(config, option.group), option.name)


def kernel_switches(config) -> dict:
    """{switch name: on} of every compiled switch an option sets, for a config's engine (each name a field of
    the kernel's KernelSwitches, which the launch fills from this dict)."""
    return {o.switch: value(config, o) == o.switch_on for o in OPTIONS if o.switch}


def engine_options(config) -> dict:
    """{(group, name): value} of the ENGINE options outside the shared groups (those every variant of a launch
    must share besides the groups themselves)."""
    return {(o.group, o.name): value(config, o) for o in OPTIONS if o.acts == ENGINE and o.group not in SHARED_GROUPS}
