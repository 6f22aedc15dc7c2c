"""Reads the result of studies/contact_models.toml: how much of the Figure 13 map depends on the contact model
and on the contact filter's cut-off. Prints, per case, the final vertical deviation and gradient relative to
the paper's model (Hertz, the filter at each vehicle's 2 a0) for the short repairs (lambda = 10 mm) and the
long ones (lambda >= 30 mm); and the contact models' response to roughness H(L) beside the elastic half-space's
sin(ka)/(ka). Draws both into docs/contact_models.png.

    diffwear run studies/contact_models.toml --out out/contact_models
    python studies/contact_models.py out/contact_models/result.npz
"""

import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
HERE = Path(__file__).resolve().parent
REFERENCE_CASE = "hertz_filter1"
METRICS = (("vertical_deviation_mm", "deviation"), ("max_gradient_mrad", "gradient"))


def relative_table(result):
    """{case: {metric: (ratios at lambda = 10 mm, ratios at lambda >= 30 mm)}} against REFERENCE_CASE."""
    case = np.array(result.swept["case"])
    lam = np.array(result.swept["variant.variation_length_m"])
    delta = np.array(result.swept["variant.magnitude_hv"])
    out = {}
    ref = case == REFERENCE_CASE
    order = np.lexsort((delta[ref], lam[ref]))
    for name in dict.fromkeys(case):
        sel = case == name
        o = np.lexsort((delta[sel], lam[sel]))
        out[name] = {}
        for metric, _ in METRICS:
            ratio = result.metrics[metric][-1][sel][o] / result.metrics[metric][-1][ref][order]
            short = lam[sel][o] < 0.02
            out[name][metric] = (ratio[short], ratio[~short])
    return out


def roughness_responses(wavelengths_m):
    """(half-space sin(ka)/(ka), equivalent ellipse, Hertz + envelope) under the paper's passenger loco."""
    from diffwear_ti import preset
    from diffwear_ti.contact.contact_response import roughness_response

    config = preset()
    return roughness_response(config, config.vehicle("passenger_loco"), wavelengths_m)[:3]


def main():
    from diffwear_ti.results.result import StudyResult

    result = StudyResult.load(sys.argv[1] if len(sys.argv) > 1 else "out/contact_models/result.npz")
    table = relative_table(result)
    print(f"final metrics after {result.mgt[-1]:g} MGT relative to {REFERENCE_CASE} (Hertz, filter at 2 a0):")
    print(f"{'case':26s}" + "".join(f"{label + ' l=10':>22s}{label + ' l>=30':>22s}" for _, label in METRICS))
    for name, row in table.items():
        cells = ""
        for metric, _ in METRICS:
            short, long_ = row[metric]
            cells += f"{short.min():>10.2f}-{short.max():<11.2f}{long_.min():>10.2f}-{long_.max():<11.2f}"
        print(f"{name:26s}{cells}")
    wavelengths = np.geomspace(0.005, 0.2, 60)
    exact, ellipse, envelope = roughness_responses(wavelengths)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ah, am) = plt.subplots(1, 2, figsize=(12, 4.2), layout="constrained")
    ah.semilogx(1e3 * wavelengths, exact, "k", lw=2, label="elastic half-space: sin(ka)/(ka)")
    ah.semilogx(1e3 * wavelengths, ellipse, "C1--", label="non_hertzian (equivalent ellipse)")
    ah.semilogx(1e3 * wavelengths, envelope, "C0", label="hertz (spring on the rigid envelope)")
    ah.axhline(0, color="0.6", lw=0.8)
    ah.set(
        xlabel="roughness wavelength L (mm)",
        ylabel="response H (force at fixed approach / k_H)",
        title="passenger loco, static load",
    )
    ah.legend(fontsize=8)
    for k, (name, row) in enumerate(table.items()):
        short, long_ = row["vertical_deviation_mm"]
        am.plot([k] * short.size, short, "o", color="C3", ms=4, label="lambda = 10 mm" if k == 0 else None)
        am.plot([k] * long_.size, long_, "s", color="C0", ms=4, label="lambda >= 30 mm" if k == 0 else None)
    am.axhline(1.0, color="k", lw=0.8)
    am.axhspan(0.85, 1.15, color="0.9", zorder=0, label="within 15 %")
    am.set_yscale("log")
    am.set_xticks(range(len(table)), list(table), rotation=30, ha="right", fontsize=7)
    am.set(
        ylabel=f"deviation after {result.mgt[-1]:g} MGT / Hertz with the filter at 2 a0",
        title="the Fig. 13 points under each case",
    )
    am.legend(fontsize=8)
    for ax in (ah, am):
        ax.grid(alpha=0.3)
    out = HERE.parent / "docs" / "contact_models.png"
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
