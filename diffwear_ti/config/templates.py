"""The configs ``diffwear init`` writes: one commented TOML per case, which runs as written.

A template writes the keys a user sets for its case, each under a comment that is its declaration's
documentation (:func:`key_docs`: the groups' ``param`` docs, choices included), and says at the top that every
other key takes its default. The numbers are the paper's (:func:`~.study_config.preset`).
"""

from __future__ import annotations

import math
import shlex
import textwrap
from pathlib import Path

from ..core.errors import ParameterError
from .envelope import Envelope
from .groups import Contact, Numerics, Plasticity, Rail, Section, Study, Track, Traffic, WearLaw
from .study_config import preset, toml_value
from .variant import Variant
from .vehicle import Vehicle

TEMPLATE_NAMES = ("weld", "envelope", "assess", "monte_carlo")
"""The templates, the first the default."""

FIGURE_14_VARIANT = {
    "name": "weld_repair_lambda70_delta140",
    "hardness_model": "weld_repair",
    "variation_length_m": 0.07,
    "magnitude_hv": 140.0,
    "repair_length_m": 0.03,
}
"""The paper's Figure 14 weld repair, lambda = 70 mm, Delta = 140 HV (the built-in default study's variant)."""

RAIL_KEYS = (
    "density_kg_m3",
    "youngs_modulus_pa",
    "poisson_ratio",
    "area_m2",
    "second_moment_m4",
    "hardness_hv",
    "crown_radius_m",
)
TRACK_KEYS = (
    "sleeper_spacing_m",
    "pad_stiffness_n_m",
    "pad_damping_ratio",
    "sleeper_mass_kg",
    "ballast_stiffness_n_m",
    "ballast_damping_ratio",
)
VEHICLE_KEYS = (
    "name",
    "speed_km_h",
    "axle_load_t",
    "unsprung_mass_kg",
    "tractive_torque_n_m",
    "wheel_inertia_kg_m2",
    "wheel_radius_m",
    "tonnage_share",
)
MONTE_CARLO_TRAFFIC = {
    "samples_per_vehicle": 3,
    "speed_cv": 0.1,
    "axle_load_cv": 0.05,
    "torque_cv": 0.2,
    "friction_cv": 0.1,
}
"""studies/monte_carlo.toml's traffic: 3 passages per loco type and step, drawn around the nominal values."""
WIDTH = 120
"""Longest line written, characters."""

RAIL_COMMENT = (
    "The rail: 60E1 section, R260 steel (the paper's Table 1). Every template's parent rail is the paper's "
    "274 HV, given as hardness_hv (a grade alone would give its range's middle: R260's is 294.7 HV); "
    'section = "60E1" would set area_m2 and second_moment_m4 from EN 13674-1.'
)
"""The comment over every template's [rail]: the parent hardness the templates agree on, and where it comes from."""

GROUPS = (Rail, Track, Section, Vehicle, Contact, WearLaw, Numerics, Study, Traffic, Plasticity, Variant, Envelope)


def key_docs() -> dict:
    """{'group.key': documentation} of every declared key (a template's comments)."""
    return {key: doc for group in GROUPS for key, doc, _ in group.describe()}


def toml_number(value) -> str:
    """A value as TOML, a large or small float in engineering form (210.0e9, 30.38e-6) where that reads back
    to the same float."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_number(v) for v in value) + "]"
    if not isinstance(value, float) or value == 0 or not math.isfinite(value) or 1e-3 <= abs(value) < 1e5:
        return toml_value(value)
    exponent = 3 * math.floor(math.log10(abs(value)) / 3)
    mantissa = f"{value / 10.0**exponent:.12g}"
    text = f"{mantissa}{'' if '.' in mantissa else '.0'}e{exponent}"
    return text if float(text) == value else toml_value(value)


def comment(text: str, prefix: str = "") -> list:
    """``text`` as comment lines of at most WIDTH characters (joined by spaces, they give ``text`` back)."""
    lead = prefix + "# "
    return [
        lead + line for line in textwrap.wrap(text, WIDTH - len(lead), break_long_words=False, break_on_hyphens=False)
    ]


def table(title: str, values: dict, array: bool = False, prefix: str = "", group: str | None = None) -> list:
    """A TOML table (``[[title]]`` if ``array``), each key under its documentation; ``prefix`` '# ' writes it
    commented out. ``group`` names the declarations the keys are looked up in (default: the title; for
    ``sweep``, every key is a dotted key of its own group)."""
    docs = key_docs()
    lines = [f"{prefix}[[{title}]]" if array else f"{prefix}[{title}]"]
    for key, value in values.items():
        dotted = key if title == "sweep" else f"{group or title}.{key}"
        lines += comment(docs[dotted], prefix)
        lines.append(f"{prefix}{toml_key(key)} = {toml_number(value)}")
    return lines


def toml_key(key: str) -> str:
    return f'"{key}"' if "." in key else key


def paper_tables(rail_keys=RAIL_KEYS, rail_extra=None) -> list:
    """The blocks of the paper's track and traffic: [rail], [track], [contact] and the two locos."""
    data = preset().to_dict()
    rail = {k: data["rail"][k] for k in rail_keys} | (rail_extra or {})
    blocks = [
        comment(RAIL_COMMENT) + table("rail", rail),
        comment("The track: discrete supports, one rail seat per sleeper.")
        + table("track", {k: data["track"][k] for k in TRACK_KEYS}),
        table("contact", {"friction_coefficient": data["contact"]["friction_coefficient"]}),
    ]
    for i, vehicle in enumerate(data["vehicle"]):
        lead = (
            comment("The traffic: one [[vehicle]] per vehicle type; their tonnage shares sum to 1.") if i == 0 else []
        )
        blocks.append(lead + table("vehicle", {k: vehicle[k] for k in VEHICLE_KEYS}, array=True))
    return blocks


def head(text: str, command: str) -> list:
    """The opening comment: what the case is, the command that runs it, and where every other key is."""
    return (
        comment(text)
        + ["#", "#   " + command, "#"]
        + comment(
            "Only the keys this case sets are written, each under its documentation (meaning and unit); "
            "every other key takes its default: docs/keys.md lists every key, its meaning, unit and "
            "default."
        )
    )


def weld_blocks(run: str) -> list:
    sweep = {"variant.variation_length_m": [0.01, 0.07]}
    return [
        head(
            "A weld repair under mixed traffic: the paper's Figure 14 case (Sichani & Bezin), variation length "
            "lambda = 70 mm and hardness magnitude Delta = 140 HV, under equal tonnages of passenger and "
            "freight locos, to 50 MGT. Written by 'diffwear init --template weld'; it runs as written:",
            f"diffwear run {run}",
        ),
        *paper_tables(),
        table("study", {"total_mgt": 50.0}),
        comment("The rail case: the weld repair's hardness along the wear section.")
        + table("variant", dict(FIGURE_14_VARIANT), array=True),
        comment(
            "A sweep: every combination of its values becomes one variant, all run together. Remove the "
            "leading '# ' of the lines below to run lambda = 10 and 70 mm, the paper's Figure 14 pair (each "
            "value replaces the variant's variation_length_m)."
        )
        + table("sweep", sweep, prefix="# "),
    ]


def envelope_blocks(run: str) -> list:
    variant = {"name": "weld_repair", "hardness_model": "weld_repair", "repair_length_m": 0.03}
    return [
        head(
            "The acceptance envelope of a weld repair: for each hardness magnitude Delta, the longest "
            "variation length lambda for which the rail stays within every limit through the service life, "
            "under the paper's track and mixed traffic. Written by 'diffwear init --template envelope'; it "
            "runs as written (a search over many weld repairs: minutes):",
            f"diffwear envelope {run}",
        ),
        *paper_tables(),
        comment("The weld repair whose lambda and Delta the search varies (its own lambda and Delta are replaced).")
        + table("variant", variant, array=True),
        comment("The search, the service life and the limits.") + table("envelope", Envelope().to_dict()),
    ]


def assess_blocks(run: str, example: str) -> list:
    study = {"total_mgt": 50.0, "flatness_limit_mm": 0.2, "gradient_limit_mrad": 0.0, "ramp_limit_mrad": 7.0}
    return [
        head(
            "The track, traffic, service life and limits measured welds are assessed under: every weld's "
            "hardness traverse becomes one variant, and assessment.csv gives the MGT each weld first breaks a "
            "limit. Written by 'diffwear init --template assess'. Run it with your welds' traverses, CSV files "
            "of position (mm from the weld centre) and hardness (HV), or folders of them; a NAME_geometry.csv "
            "beside NAME.csv is that weld's measured profile (docs/workflows.md). For example, with the "
            "example traverses of the project's source tree, studies/welds:",
            f"diffwear assess {run} {example}",
        ),
        *paper_tables(RAIL_KEYS, {"grade": "R260"}),
        comment("The service life and the limits the welds are judged against.") + table("study", study),
    ]


def monte_carlo_blocks(run: str) -> list:
    return [
        head(
            "Monte Carlo traffic: the paper's Figure 14 weld repair (lambda = 70 mm, Delta = 140 HV) under "
            "traffic drawn per passage: every wear step, each loco type runs samples_per_vehicle passages "
            "with speed, axle load, torque and friction drawn around its nominal values. The sweep over "
            "traffic.seed gives 8 realisations: monte_carlo.csv holds their mean and percentiles, "
            "exceedance.csv the MGT each first breaks a limit. Written by 'diffwear init --template "
            "monte_carlo'; it runs as written:",
            f"diffwear run {run}",
        ),
        *paper_tables(),
        table("study", {"total_mgt": 50.0}),
        table("traffic", dict(MONTE_CARLO_TRAFFIC)),
        table("variant", dict(FIGURE_14_VARIANT), array=True),
        comment("Every seed one realisation of the traffic, all run together.")
        + table("sweep", {"traffic.seed": list(range(1, 9))}),
    ]


def template_text(name: str, path) -> str:
    """The text of template ``name`` for the file ``path`` (its commands name it)."""
    path = Path(path)
    file = shlex.quote(path.name)
    out = shlex.quote(f"{path.stem}_out")
    if name == "weld":
        blocks = weld_blocks(f"{file} --out {out}")
    elif name == "envelope":
        blocks = envelope_blocks(f"{file} --out {out}")
    elif name == "assess":
        blocks = assess_blocks(file, f"studies/welds --out {out}")
    elif name == "monte_carlo":
        blocks = monte_carlo_blocks(f"{file} --out {out}")
    else:
        raise ParameterError("--template", f"no template {name!r} (the templates: {', '.join(TEMPLATE_NAMES)})")
    return "\n\n".join("\n".join(block) for block in blocks) + "\n"
