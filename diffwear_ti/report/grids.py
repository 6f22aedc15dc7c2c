"""The axes of a sweep over two numeric keys, as the contour figures draw them: which keys, the grid of a value
over them, and each key's axis label and unit."""

from __future__ import annotations

import numpy as np

from ..config.calibration import DRAW_KEY
from ..config.keys import declared_unit

LABEL_CLEARANCE_PX = 2.0
"""The least gap between a contour label and the axes' edge, pixels."""

DRAW_KEYS = ("traffic.seed", DRAW_KEY)
"""The swept keys whose values are draws, not points: a Monte Carlo's seeds and a calibration's parameter draws."""


def drawn_keys(result):
    """The draw keys of DRAW_KEYS the result sweeps over more than one value."""
    return [k for k in DRAW_KEYS if k in result.swept and len(set(result.swept[k])) > 1]


def has_realisations(result) -> bool:
    """Whether the variants are realisations of points (a Monte Carlo or a calibration's draws): the figures then
    draw statistics over them, not each one."""
    return bool(drawn_keys(result))


def point_groups(result):
    """[(label, variants)]: the variants grouped by the point of the swept keys but the draw keys, in the order of
    their first variant; the label names the point (``variation_length=0.07__magnitude_hv=140.0``), or where nothing
    else is swept is the variants' name without its draw (``weld_repair`` of ``weld_repair__seed=1``)."""
    keys = [k for k in result.swept if k not in DRAW_KEYS]
    groups = {}
    for v in range(len(result.variant_names)):
        groups.setdefault(tuple(result.swept[k][v] for k in keys), []).append(v)
    return [
        (
            "__".join(f"{k.split('.')[-1]}={x}" for k, x in zip(keys, point))
            or result.variant_names[members[0]].split("__")[0],
            members,
        )
        for point, members in groups.items()
    ]


def numeric_sweep_axes(result):
    """The two numeric swept keys other than the draw keys (DRAW_KEYS), or None."""
    keys = [
        k
        for k, vals in result.swept.items()
        if k not in DRAW_KEYS and all(isinstance(x, (int, float)) for x in vals) and len(set(vals)) > 1
    ]
    return keys[:2] if len(keys) >= 2 else None


def grid_of(result, values, xkey, ykey, reduce=np.mean):
    """(xs, ys, grid): the per-variant ``values`` on the grid of the two swept keys, ``reduce`` over the variants
    at one point (the realisations of a Monte Carlo), NaN where none is."""
    xs = sorted(set(result.swept[xkey]))
    ys = sorted(set(result.swept[ykey]))
    grid = np.full((len(ys), len(xs)), np.nan)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            sel = [v for v in range(len(values)) if result.swept[xkey][v] == x and result.swept[ykey][v] == y]
            if sel:
                grid[i, j] = reduce(np.asarray(values)[sel])
    return np.array(xs), np.array(ys), grid


KEY_UNITS = (
    ("_mpa_per_hv", "MPa per HV", 1.0),
    ("_mm_per_mgt", "mm per MGT", 1.0),
    ("_kg_m3", "kg/m^3", 1.0),
    ("_n_m", "N m", 1.0),
    ("_km_h", "km/h", 1.0),
    ("_m_s", "m/s", 1.0),
    ("_kg_m2", "kg m^2", 1.0),
    ("_m2", "m^2", 1.0),
    ("_m4", "m^4", 1.0),
    ("_mm", "mm", 1.0),
    ("_m", "mm", 1e3),
    ("_hv", "HV", 1.0),
    ("_mrad", "mrad", 1.0),
    ("_rad", "rad", 1.0),
    ("_mpa", "MPa", 1.0),
    ("_pa", "Pa", 1.0),
    ("_hz", "Hz", 1.0),
    ("_kg", "kg", 1.0),
    ("_mgt", "MGT", 1.0),
    ("_t", "t", 1.0),
    ("_s", "s", 1.0),
    ("_n", "N", 1.0),
)
"""The unit endings of key names (a longer ending before one it ends with): the end taken off a name for its
label, and for a key the config's tables do not declare, its axis unit and the factor to it (lengths in mm)."""
KEY_NAMES = {
    "variant.variation_length_m": "variation length lambda",
    "variant.magnitude_hv": "hardness variation Delta",
}


AXIS_UNITS = {"m": ("mm", 1e3), "tonnes": ("t", 1.0)}
"""A declared unit drawn otherwise on an axis: (axis unit, factor from the key's unit)."""


def key_axis(key):
    """(label with its unit, factor from the key's unit to the axis's) of a swept key: the unit the key's
    documentation declares (config.keys.declared_unit; ``_n_m`` is N/m in a stiffness, N m in a torque), the name
    without its unit's ending; a key the tables do not declare takes its unit from that ending."""
    name = key.split(".")[-1]
    ending = next((e for e in KEY_UNITS if name.endswith(e[0])), None)
    text = KEY_NAMES.get(key, (name[: -len(ending[0])] if ending else name).replace("_", " "))
    unit = declared_unit(key)
    if unit is not None:
        shown, factor = AXIS_UNITS.get(unit, (unit, 1.0))
        return f"{text} ({shown})", factor
    return (f"{text} ({ending[1]})", ending[2]) if ending else (text, 1.0)


def label_inside(ax, contours, fmt, fontsize):
    """One label per level of ``contours``, at the point of its line farthest from the axes' edges, moved inwards
    where even there it would cross an edge (a line that runs along an edge), so that no label is cut off (clabel's
    own places lie anywhere on the line, the edges included); returns the labels. Call it once the figure is laid
    out (:func:`label_all_inside`): a layout shrinks the axes, not the text."""
    renderer = ax.figure.canvas.get_renderer()
    to_pixels, box = ax.transData.transform, ax.bbox
    places = []
    for path in contours.get_paths():
        if len(path.vertices):
            px = to_pixels(path.vertices)
            room = np.minimum(
                np.minimum(px[:, 0] - box.x0, box.x1 - px[:, 0]), np.minimum(px[:, 1] - box.y0, box.y1 - px[:, 1])
            )
            places.append(tuple(path.vertices[int(np.argmax(room))]))
    labels = ax.clabel(contours, manual=places, fmt=fmt, fontsize=fontsize) if places else []
    for label in labels:
        extent, gap = label.get_window_extent(renderer), LABEL_CLEARANCE_PX
        dx = max(0.0, box.x0 + gap - extent.x0) - max(0.0, extent.x1 - box.x1 + gap)
        dy = max(0.0, box.y0 + gap - extent.y0) - max(0.0, extent.y1 - box.y1 + gap)
        if dx or dy:
            label.set_position(ax.transData.inverted().transform(to_pixels(label.get_position()) + (dx, dy)))
    return labels


def lay_out_once(fig):
    """Computes the figure's layout as a draw would, and keeps it: no layout engine is left to run it again (a draw
    or a savefig would, for each file)."""
    import matplotlib

    engine = fig.get_layout_engine()
    if engine is not None:
        engine.execute(fig)
    with matplotlib.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)  # none at all: savefig lays out again even for a placeholder ("none")


def label_all_inside(fig, pending):
    """Lays the figure out for good (:func:`lay_out_once`: add nothing to it after), then labels each (axes,
    contours, fmt, fontsize) of ``pending`` with :func:`label_inside` (labels inside the axes change no layout)."""
    lay_out_once(fig)
    for ax, contours, fmt, fontsize in pending:
        ax.autoscale_view()  # the limits a draw would take, now
        label_inside(ax, contours, fmt, fontsize)
