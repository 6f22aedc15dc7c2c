"""What each stage of the ensemble kernel costs: the weld study's wear steps (studies/bench_weld_study.py, Hertz
contact) timed with the kernel whole and with one stage at a time taken out (a ``ti.func`` of the same signature
that does nothing, put in the kernel's module before it compiles), each in a fresh process; a stage's cost is the
time it saves. The results of a variant with a stage out are not the study's: only their times are read.

    python studies/stage_costs.py [--threads N] [--launches 4] [--repeats 3]

Prints per variant the median seconds of the dynamics kernel's launches after the first (the first includes
its load from the cache) and of the contact-row kernel's, over ``--repeats`` processes run in turn, and each
stage's share of the whole kernel's time. ``python studies/stage_costs.py --variant NAME`` runs one process.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

# variant -> what it takes out (checked in this order, each alone)
VARIANTS = {
    "whole": "nothing",
    "no_wear": "wear_stage: the slip zone's wear and its deposit",
    "no_section": "section_stage: plasticity margins and the section's extremes",
    "no_traction": "with_traction's creep force (the deposit point kept)",
    "no_modes": "free_response and advance_modes: the modal step (the rail then moves by its compliance alone)",
    "no_rotation": "rotate: the driven wheel's rotational step",
}


def patch_stages(variant):
    """Put the variant's do-nothing stage into the kernel's modules (before the first compile)."""
    import taichi as ti

    from diffwear_ti.engine import kernel, stages
    from diffwear_ti.engine.state import Member, ModalStrides, StepContact, Wheel

    if variant == "no_wear":
        @ti.func
        def no_wear(wear_rows: ti.template(), m: ti.i32, wheel: Wheel, contact: StepContact, p: Member,
                    x_wheel: ti.f64, tables: ti.template(), section: ti.template(), modes: ti.template(),
                    switch: ti.template()):
            pass

        kernel.wear_stage = no_wear
    elif variant == "no_section":
        @ti.func
        def no_section(ext, wheel: Wheel, contact: StepContact, p: Member, tables: ti.template(),
                       section: ti.template(), switch: ti.template()):
            return ext

        kernel.section_stage = no_section
    elif variant == "no_traction":
        @ti.func
        def deposit_only(contact: StepContact, wheel: Wheel, p: Member, x_wheel: ti.f64,
                         switch: ti.template()) -> StepContact:
            out = contact
            out.x_deposit = contact.x_contact
            return out

        stages.with_traction = deposit_only
    elif variant == "no_modes":
        @ti.func
        def no_free(modal: ti.template(), strides: ModalStrides, m: ti.i32, phi: ti.template(), coef: ti.template(),
                    e: ti.i32, shape) -> ti.f64:
            return 0.0

        @ti.func
        def no_advance(modal: ti.template(), strides: ModalStrides, m: ti.i32, coef: ti.template(), force: ti.f64):
            pass

        stages.free_response, stages.advance_modes = no_free, no_advance
    elif variant == "no_rotation":
        @ti.func
        def no_rotate(wheel: Wheel, p: Member, contact: StepContact, dt: ti.f64) -> ti.f64:
            return wheel.omega

        kernel.rotate = no_rotate
    elif variant != "whole":
        raise SystemExit(f"--variant: one of {', '.join(VARIANTS)}")


def one_variant(variant, threads, launches):
    """Launches the first wear step of the study ``launches`` + 1 times with the variant's kernel (the shared
    run-ins and the first launch not counted), and builds its contact rows as often; prints a JSON line of the
    seconds."""
    from bench_weld_study import weld_variants

    from diffwear_ti import preset
    from diffwear_ti.engine.backend import init_taichi
    from diffwear_ti.study.wear_study import WearStudy

    init_taichi("cpu", threads=threads)
    patch_stages(variant)
    study = WearStudy(preset().replace(variants=weld_variants()))
    profile = study.initial_profile_m
    members, rows, _ = study.step_members(profile)
    seconds = {}
    def dynamics():
        study.engine.run(members, rows, record=False, hardness_hv=study.hardness_hv, wear_scale=study.wear_scale)

    for kind, launch in (("dynamics_s", dynamics), ("rows_s", lambda: study.step_members(profile))):
        launch()
        start = time.perf_counter()
        for _ in range(launches):
            launch()
        seconds[kind] = time.perf_counter() - start
    print(json.dumps(dict(seconds, launches=launches)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--launches", type=int, default=4)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--variant", default=None, help="run one variant in this process")
    args = parser.parse_args()
    if args.variant:
        one_variant(args.variant, args.threads, args.launches)
        return
    runs = {name: [] for name in VARIANTS}
    threads = [] if args.threads is None else ["--threads", str(args.threads)]
    for _ in range(args.repeats):
        for name in VARIANTS:  # in turn, so that the machine's load falls on every variant alike
            command = [sys.executable, __file__, "--variant", name, "--launches", str(args.launches), *threads]
            done = subprocess.run(command, capture_output=True, text=True, check=True)
            runs[name].append(json.loads(done.stdout.strip().splitlines()[-1]))
    median = {name: {k: statistics.median(r[k] for r in rs) for k in ("dynamics_s", "rows_s")}
              for name, rs in runs.items()}
    whole = median["whole"]["dynamics_s"]
    launches = runs["whole"][0]["launches"]
    print(f"{launches} launches after the first, medians of {args.repeats} processes each; "
          f"contact rows {median['whole']['rows_s']:.3f} s")
    print(f"whole dynamics kernel {whole:.3f} s ({1e3 * whole / launches:.1f} ms a launch)")
    for name, what in VARIANTS.items():
        if name != "whole":
            saved = whole - median[name]["dynamics_s"]
            print(f"  {name:12s} {median[name]['dynamics_s']:.3f} s: saves {saved:.3f} s ({100 * saved / whole:.0f} %)"
                  f"  [{what}]")


if __name__ == "__main__":
    main()
