"""Writes the three synthetic hardness traverses of this folder (run from anywhere; the files are committed).

Each is what a hardness survey across a weld would give: HV10 every 2 mm over +-100 mm from the weld centre,
with a measurement scatter of 4 HV (seeded). ``weld_A``: a flash-butt weld, a narrow soft HAZ (lambda = 15 mm,
Delta = 60 HV); ``weld_B``: an aluminothermic repair, a wide soft HAZ and softer weld metal (lambda = 45 mm,
Delta = 120 HV, weld metal 240 HV over 30 mm); ``weld_C``: as weld_B but asymmetric (the HAZ 30 mm on one side,
60 mm on the other) and with its measured geometry, a 0.05 mm dip over 200 mm (``weld_C_geometry.csv``).
"""

from pathlib import Path

import numpy as np

from diffwear_ti.physics.profiles import weld_repair_hardness

HERE = Path(__file__).resolve().parent
PARENT_HV = 274.0
POSITIONS_MM = np.arange(-100.0, 100.0 + 1e-9, 2.0)


def write(name, hardness_hv, header):
    rng = np.random.default_rng(sum(map(ord, name)))
    measured = hardness_hv + rng.normal(0.0, 4.0, hardness_hv.shape)
    lines = [f"# {header}", "position_mm,hardness_hv"] + [f"{x:g},{h:.1f}" for x, h in zip(POSITIONS_MM, measured)]
    (HERE / f"{name}.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


def main():
    x = 1e-3 * POSITIONS_MM
    write(
        "weld_A",
        weld_repair_hardness(x, PARENT_HV, 0.015, 60.0, 0.0, 0.02),
        "synthetic flash-butt weld: lambda 15 mm, Delta 60 HV, HV10 every 2 mm, scatter 4 HV",
    )
    write(
        "weld_B",
        weld_repair_hardness(x, PARENT_HV, 0.045, 120.0, 0.0, 0.03, weld_hv=240.0),
        "synthetic aluminothermic repair: lambda 45 mm, Delta 120 HV, weld metal 240 HV over 30 mm",
    )
    left = weld_repair_hardness(x, PARENT_HV, 0.030, 120.0, 0.0, 0.03, weld_hv=240.0)
    right = weld_repair_hardness(x, PARENT_HV, 0.060, 120.0, 0.0, 0.03, weld_hv=240.0)
    write(
        "weld_C",
        np.where(x < 0, left, right),
        "synthetic asymmetric repair: HAZ lambda 30 mm before the weld, 60 mm after; Delta 120 HV",
    )
    dip = -0.025 * (1 + np.cos(np.pi * np.clip(POSITIONS_MM / 100.0, -1, 1)))
    lines = ["# measured vertical profile of weld_C: a 0.05 mm dip over 200 mm", "position_mm,height_mm"]
    lines += [f"{p:g},{z:.4f}" for p, z in zip(POSITIONS_MM, dip)]
    (HERE / "weld_C_geometry.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
