"""The contact-row kernel against its float64 reference, passage.contact_row."""

import numpy as np
import pytest

from diffwear_ti.engine import layouts, section_grid
from diffwear_ti.physics import profiles


@pytest.fixture(scope="module")
def builder(taichi_cpu, paper):
    from diffwear_ti.engine.contact_rows import ContactRowBuilder

    section = section_grid.SectionGeometry.from_config(paper, paper.track.sleeper_spacing_m * paper.numerics.model_bays)
    return ContactRowBuilder(paper, section), section


def test_rows_kernel_equals_the_numpy_reference(builder, paper):
    """Every channel of every pair to 1e-12 relative (the same arithmetic; the least-squares sums differ in
    order), the envelope, shift and two-point flags exactly: a smooth bump, a flat rail, a rough dipped weld
    and a short deep dip that is concave beyond the wheel (two-point contact)."""
    rows_builder, section = builder
    x = section.section_x() - section.start_m
    rng = np.random.default_rng(3)
    profs = np.stack(
        [
            profiles.cosine_irregularity(x, 0.5, 0.2, 1e-4),
            np.zeros_like(x) - 2e-5,
            1e-6 * np.cumsum(rng.standard_normal(x.size)) * 0.1 + profiles.dipped_weld(x, 0.5, 0.01, 0.4),
            profiles.cosine_irregularity(x, 0.5, 0.01, -4e-4),
        ]
    )
    pairs = [rows_builder.pair_row(paper, v, k) for k in range(len(profs)) for v in paper.vehicles]
    rows = rows_builder.build(profs, pairs)
    kernel = rows.to_numpy()
    reference = np.array(
        [section_grid.contact_row(profs[k], paper, v, section) for k in range(len(profs)) for v in paper.vehicles]
    )
    exact = (layouts.CONTACT_ROW.zc_m, layouts.CONTACT_ROW.shift_m, layouts.CONTACT_ROW.two_point)
    for c, name in enumerate(layouts.CONTACT_ROW.names):
        if c in exact:
            assert np.array_equal(kernel[:, c], reference[:, c]), name
        else:
            scale = np.max(np.abs(reference[:, c]))
            assert np.max(np.abs(kernel[:, c] - reference[:, c])) <= 1e-12 * scale, name
    assert reference[6:, layouts.CONTACT_ROW.two_point].any()  # the deep dip is two-point somewhere
    assert np.allclose(rows.first_points, reference[:, :, 0], rtol=1e-12, atol=0)
    # before the section the rail is level: the first point is the flat rail's Hertz data, the section's level
    flat = reference[2, :, 0]
    assert flat[layouts.CONTACT_ROW.zc_m] == -2e-5 and flat[layouts.CONTACT_ROW.shift_m] == 0.0
