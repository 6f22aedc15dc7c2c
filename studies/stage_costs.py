"""What each stage of the ensemble kernel costs: one wear step of the weld study (studies/bench_weld_study.py,
Hertz contact) launched with the kernel as it is and with one stage run twice at each time step, each in a fresh
process (the variant's ``ti.func`` put into the kernel's modules before they compile); a stage's cost is the time
the second run adds. Each stage is one the passage's dynamics do not depend on, or one that gives the same
values a second time, so the twice-run kernel follows the same passage (its wear and extremes count twice).

    python studies/stage_costs.py [--threads N] [--launches 4] [--repeats 3]

Prints the median seconds (wall, and CPU of the process, which a busy machine moves less) of the dynamics
kernel's launches after the first (the first includes its load from the cache) and of the contact-row kernel's,
over ``--repeats`` processes run in turn, and each stage's share of the whole kernel's CPU time; the rest (the
contact solve, advance_modes, the loop) is what no stage here accounts for.
``python studies/stage_costs.py --variant NAME`` runs one process.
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

# variant -> the stage it runs twice
VARIANTS = {
    "whole": "nothing twice",
    "free_response": "free_response: each mode's deflection at the contact point (its half of the step's one pass "
    "over the modes; advance_modes's half is as long)",
    "wear": "wear_stage: the slip zone's wear and its deposit",
    "section": "section_stage: plasticity margins and the section's extremes",
    "traction": "with_traction: Carter's creep force and the deposit point",
    "contact_at": "contact_at: the contact row's values at the wheel and the track element under it",
}


def patch_stages(variant):
    """Put the variant's twice-run stage into the kernel's modules (before the first compile)."""
    import taichi as ti

    from diffwear_ti.engine import contact_stage, kernel, stages
    from diffwear_ti.engine.state import Member, StepContact, Wheel

    wear_stage, section_stage = kernel.wear_stage, kernel.section_stage

    @ti.func
    def unshared(contact: StepContact) -> StepContact:
        """The same contact as values the compiler cannot tell are the same (x + 0.0 is x, but not foldable
        without fast math), so that the second run of a stage is computed, not reused."""
        out = contact
        out.p_peak, out.p_ellipse = contact.p_peak + 0.0, contact.p_ellipse + 0.0
        out.saturation = contact.saturation + 0.0
        return out

    free_mode, with_traction, contact_at = contact_stage.free_mode, stages.with_traction, stages.contact_at
    if variant == "free_response":

        @ti.func
        def free_mode_twice(
            modal: ti.template(),
            z: ti.i32,
            col: ti.i32,
            j: ti.i32,
            phi: ti.template(),
            coef: ti.template(),
            e: ti.i32,
            shape,
        ) -> ti.f64:
            first = free_mode(modal, z, col, j, phi, coef, e, shape)
            return 0.5 * (first + free_mode(modal, z, col, j, phi, coef, e, shape))

        contact_stage.free_mode = free_mode_twice
    elif variant == "wear":

        @ti.func
        def wear_twice(
            wear_rows: ti.template(),
            m: ti.i32,
            wheel: Wheel,
            contact: StepContact,
            p: Member,
            x_wheel: ti.f64,
            tables: ti.template(),
            section: ti.template(),
            modes: ti.template(),
            switch: ti.template(),
        ):
            wear_stage(wear_rows, m, wheel, contact, p, x_wheel, tables, section, modes, switch)
            wear_stage(wear_rows, m, wheel, unshared(contact), p, x_wheel, tables, section, modes, switch)

        kernel.wear_stage = wear_twice
    elif variant == "section":

        @ti.func
        def section_twice(
            ext,
            wheel: Wheel,
            contact: StepContact,
            p: Member,
            tables: ti.template(),
            section: ti.template(),
            switch: ti.template(),
        ):
            once = section_stage(ext, wheel, contact, p, tables, section, switch)
            return section_stage(once, wheel, unshared(contact), p, tables, section, switch)

        kernel.section_stage = section_twice
    elif variant == "traction":

        @ti.func
        def traction_twice(
            contact: StepContact, wheel: Wheel, p: Member, x_wheel: ti.f64, switch: ti.template()
        ) -> StepContact:
            once = with_traction(contact, wheel, p, x_wheel, switch)
            return with_traction(unshared(once), wheel, p, x_wheel, switch)

        stages.with_traction = traction_twice
    elif variant == "contact_at":

        @ti.func
        def contact_at_twice(
            rows: ti.template(), row_index: ti.i32, engine: ti.template(), x_wheel: ti.f64, n_elements: ti.i32
        ):
            row, x_contact, e, shape = contact_at(rows, row_index, engine, x_wheel, n_elements)
            again, x_again, e_again, shape_again = contact_at(rows, row_index, engine, x_wheel + 0.0, n_elements)
            return 0.5 * (row + again), 0.5 * (x_contact + x_again), ti.max(e, e_again), 0.5 * (shape + shape_again)

        stages.contact_at = contact_at_twice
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

    for kind, launch in (("dynamics", dynamics), ("rows", lambda: study.step_members(profile))):
        launch()
        start, cpu = time.perf_counter(), time.process_time()
        for _ in range(launches):
            launch()
        seconds[f"{kind}_s"], seconds[f"{kind}_cpu_s"] = time.perf_counter() - start, time.process_time() - cpu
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
    keys = ("dynamics_s", "rows_s", "dynamics_cpu_s", "rows_cpu_s")
    median = {name: {k: statistics.median(r[k] for r in rs) for k in keys} for name, rs in runs.items()}
    whole, whole_cpu = median["whole"]["dynamics_s"], median["whole"]["dynamics_cpu_s"]
    launches = runs["whole"][0]["launches"]
    print(
        f"{launches} launches after the first, medians of {args.repeats} processes each (wall s, and CPU s of "
        f"the process); contact rows {median['whole']['rows_s']:.3f} s (cpu {median['whole']['rows_cpu_s']:.3f})"
    )
    print(f"whole dynamics kernel {whole:.3f} s (cpu {whole_cpu:.3f}; {1e3 * whole / launches:.1f} ms a launch)")
    for name, what in VARIANTS.items():
        if name != "whole":
            cost, cost_cpu = median[name]["dynamics_s"] - whole, median[name]["dynamics_cpu_s"] - whole_cpu
            print(
                f"  {name:14s} twice {median[name]['dynamics_s']:.3f} s: costs {cost:.3f} s, cpu {cost_cpu:.3f} s "
                f"({100 * cost_cpu / whole_cpu:.0f} % of the kernel's CPU)  [{what}]"
            )


if __name__ == "__main__":
    main()
