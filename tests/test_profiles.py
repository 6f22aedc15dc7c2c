import numpy as np
import pytest

from diffwear_ti.physics import profiles

X = np.linspace(0.0, 1.0, 10001)


def test_weld_repair_hardness_shape():
    lam, delta, lr = 0.07, 140.0, 0.03
    h = profiles.weld_repair_hardness(X, 274.0, lam, delta, 0.5, lr)
    assert h.max() == pytest.approx(274 + 70, abs=0.01)
    assert h.min() == pytest.approx(274 - 70, abs=0.01)
    # peak at lambda/4 from the fusion line, trough at 3 lambda/4, symmetric about the centre
    peak = X[np.argmax(np.where(X > 0.5, h, 0))]
    assert peak == pytest.approx(0.5 + lr / 2 + lam / 4, abs=2e-4)
    assert np.allclose(h, h[::-1], atol=1e-9)
    inside = np.abs(X - 0.5) < lr / 2
    far = np.abs(X - 0.5) > lr / 2 + lam
    assert np.all(h[inside] == 274.0) and np.all(h[far] == 274.0)
    # one full period: mean hardness over each HAZ is the parent's
    haz = (X > 0.5 + lr / 2) & (X < 0.5 + lr / 2 + lam)
    assert h[haz].mean() == pytest.approx(274.0, abs=0.5)


def test_weld_hardness_refuses_bad_input():
    with pytest.raises(ValueError, match="variation_length_m"):
        profiles.weld_repair_hardness(X, 274, 0.0, 100, 0.5, 0.03)
    with pytest.raises(ValueError, match="magnitude_hv"):
        profiles.weld_repair_hardness(X, 274, 0.05, 600, 0.5, 0.03)


def test_cosine_and_dipped_weld():
    z = profiles.cosine_irregularity(X, 0.5, 0.2, 1e-4)
    assert z.max() == pytest.approx(1e-4) and z[X < 0.4].max() == 0 and z[X > 0.6].max() == 0
    dip = profiles.dipped_weld(X, 0.5, 0.02, 0.2)
    assert dip.min() == pytest.approx(-0.01 * 0.1)
    slope = np.diff(dip) / np.diff(X)
    assert np.allclose(slope[(X[:-1] > 0.41) & (X[:-1] < 0.49)], -0.01)
    assert np.allclose(slope[(X[:-1] > 0.51) & (X[:-1] < 0.59)], 0.01)


def test_csv_profiles(tmp_path):
    path = tmp_path / "h.csv"
    path.write_text("# measured\nposition_mm,hardness_hv\n0,270\n500,330\n1000,270\n")
    h = profiles.read_hardness_csv(path, X)
    assert h[0] == 270 and h[5000] == pytest.approx(330) and h[2500] == pytest.approx(300)
    g = tmp_path / "z.csv"
    g.write_text("0,0\n500,-0.2\n1000,0\n")
    assert profiles.read_geometry_csv(g, X)[5000] == pytest.approx(-2e-4)
    bad = tmp_path / "bad.csv"
    bad.write_text("0,270\n10,abc\n")
    with pytest.raises(ValueError, match="bad.csv:2"):
        profiles.read_hardness_csv(bad, X)
    neg = tmp_path / "neg.csv"
    neg.write_text("0,270\n10,-1\n")
    with pytest.raises(ValueError, match="hardness_hv must be > 0"):
        profiles.read_hardness_csv(neg, X)


def test_traverses_as_engineers_have_them(tmp_path):
    """The same traverse read alike from a comma CSV, a semicolon CSV with decimal commas, a tab file with the
    columns swapped, a header in metres and Brinell, and a three-column file whose header names the two to read;
    a three-column file without a header, a NUL-filled file and a non-increasing one are refused naming the file
    and the line."""

    def read(name, text):
        path = tmp_path / name
        path.write_bytes(text.encode() if isinstance(text, str) else text)
        return profiles.read_profile_points(path, column_scale=1.0, value_name="hardness_hv")

    x, hv = read("comma.csv", "position_mm,hardness_hv\n-10,270.5\n0,330\n10,271\n")
    assert np.allclose(x, [-0.01, 0.0, 0.01]) and np.allclose(hv, [270.5, 330.0, 271.0])
    for name, text in (
        ("semicolon.csv", "# HV10\nPosition (mm);Hardness (HV)\n-10;270,5\n0;330\n10;271\n"),
        ("tab.txt", "hardness_hv\tposition_mm\n270.5\t-10\n330\t0\n271\t10\n"),
        ("three.csv", "sample,position_mm,hardness_hv\n1,-10,270.5\n2,0,330\n3,10,271\n"),
    ):
        x2, hv2 = read(name, text)
        assert np.allclose(x2, x) and np.allclose(hv2, hv), name
    x3, hb = read("metres_hb.csv", "x (m),HB\n-0.01,257\n0,313.5\n0.01,257\n")
    assert np.allclose(x3, x) and np.allclose(hb, np.array([257.0, 313.5, 257.0]) / 0.95)
    with pytest.raises(ValueError, match=r"three_bare.csv:1: 3 columns and no header"):
        read("three_bare.csv", "1,-10,270\n2,0,330\n")
    with pytest.raises(ValueError, match=r"nul.csv:1: holds NUL bytes"):
        read("nul.csv", b"\0" * 1000)
    with pytest.raises(ValueError, match=r"back.csv:4: positions must increase"):
        read("back.csv", "position_mm,hardness_hv\n0,270\n5,280\n4,290\n")
    with pytest.raises(ValueError, match=r"word.csv:3: expected numbers"):
        read("word.csv", "position_mm;hardness_hv\n0;270\n5;abc\n")
    heights = tmp_path / "um.csv"
    heights.write_text("position_mm,height_um\n0,0\n10,-50\n")
    _, z = profiles.read_profile_points(heights, column_scale=1e-3, value_name="height_mm")
    assert np.allclose(z, [0.0, -5e-5])  # m
