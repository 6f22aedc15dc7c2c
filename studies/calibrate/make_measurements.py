"""Writes the synthetic surveys of ``measurements/`` (run from anywhere; the files are committed).

Three welds, each a hardness traverse (HV10 every 2 mm over +-100 mm, 4 HV scatter, as in studies/welds) and
profiles measured after 10, 20 and 30 MGT every 1 mm along the 1 m wear section with 3 um of noise: what the
engine gives under calibrate.toml's track and traffic with the wear coefficients scaled by 2.7 and a hardness
exponent of 0.5 (the "truth" a calibration must find). ``weld_C`` also has a measured starting profile, a
0.03 mm dip over 200 mm (``weld_C_geometry.csv``).
"""

from pathlib import Path

import numpy as np

from diffwear_ti.answers.measurements import MeasuredWeld
from diffwear_ti.answers.synthetic import synthetic_measurements
from diffwear_ti.config.calibration import read_calibration
from diffwear_ti.config.study_config import read_toml
from diffwear_ti.physics.profiles import weld_repair_hardness

HERE = Path(__file__).resolve().parent
TRUTH = {"wear.coefficient_scale": 2.7, "wear.hardness_exponent": 0.5}
SURVEY_MGT = (10.0, 20.0, 30.0)
NOISE_M = 3e-6
WELDS = {"weld_A": (0.03, 60.0, 0.025), "weld_B": (0.05, 80.0, 0.03), "weld_C": (0.07, 40.0, 0.03)}


def write_traverse(folder, name, lam_m, delta_hv, repair_m, rng):
    x_mm = np.arange(-100.0, 100.0 + 1e-9, 2.0)
    hardness = weld_repair_hardness(1e-3 * x_mm, 274.0, lam_m, delta_hv, 0.0, repair_m) + rng.normal(0, 4.0, x_mm.size)
    lines = [
        f"# synthetic traverse: lambda {1e3 * lam_m:g} mm, Delta {delta_hv:g} HV, repair {1e3 * repair_m:g} mm",
        "position_mm,hardness_hv",
    ] + [f"{x:g},{h:.1f}" for x, h in zip(x_mm, hardness)]
    (folder / f"{name}.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_dip(path):
    x_mm = np.arange(-500.0, 500.0 + 1e-9, 1.0)
    dip = -0.015 * (1 + np.cos(np.pi * np.clip(x_mm / 100.0, -1, 1)))
    lines = ["# measured starting profile of weld_C: a 0.03 mm dip over 200 mm", "position_mm,height_mm"]
    path.write_text("\n".join(lines + [f"{x:g},{z:.5f}" for x, z in zip(x_mm, dip)]) + "\n", encoding="utf-8")


def main():
    folder = HERE / "measurements"
    folder.mkdir(exist_ok=True)
    rng = np.random.default_rng(2026)
    welds = []
    for name, (lam, delta, repair) in WELDS.items():
        write_traverse(folder, name, lam, delta, repair, rng)
        geometry = folder / f"{name}_geometry.csv" if name == "weld_C" else None
        if geometry:
            write_dip(geometry)
        welds.append(MeasuredWeld(name, folder / f"{name}.csv", geometry, ()))
    data, _, _ = read_calibration(read_toml(HERE / "calibrate.toml"))
    synthetic_measurements(data, welds, TRUTH, SURVEY_MGT, NOISE_M, seed=7, folder=folder)


if __name__ == "__main__":
    main()
