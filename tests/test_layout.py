import numpy as np
import pytest

from diffwear_ti.core.layout import Layout
from diffwear_ti.engine.layouts import MEMBER, RECORD


def test_layout_indices_counts_packing_labels():
    lay = Layout("t", [("speed_m_s", "m/s"), ("load_n", "N"), ("ratio", "-")])
    assert (lay.speed_m_s, lay.load_n, lay.ratio, lay.count) == (0, 1, 2, 3)
    row = lay.pack(load_n=2.0, ratio=3.0, speed_m_s=1.0)
    assert np.array_equal(row, [1.0, 2.0, 3.0])
    assert lay.unpack(np.stack([row, 2 * row]))["load_n"].tolist() == [2.0, 4.0]
    assert lay.label("speed_m_s") == "speed_m_s (m/s)" and lay.label("ratio") == "ratio"
    with pytest.raises(ValueError, match="missing columns"):
        lay.pack(speed_m_s=1.0)
    with pytest.raises(ValueError, match="duplicate"):
        Layout("bad", [("a", ""), ("a", "")])
    with pytest.raises(AttributeError):
        lay.speed_m_s = 5


def test_the_engine_tables_are_declared_once():
    assert MEMBER.names[MEMBER.first_step] == "first_step"
    assert len(set(RECORD.names)) == RECORD.count
