"""Benchmark of the dynamics engine: passages per second of the paper's passenger loco
(run-in plus the 1 m wear section) at 1, 10, 100 and 1000 members, against the float64 reference.

    python studies/bench_dynamics.py [--arch cpu|cuda|auto] [--threads N] [--reference-passages K] [--axles K]
        [--repeats R]

With ``--axles`` 2 or 3 each member is a bogie of that many wheels ``--axle-spacing-m`` apart on one rail, on half
a frame (``--suspension bogie``, the frame at its defaults) or independent; its passage runs until the last wheel
has gone as far as the leading one. The single wheel's rate is measured beside it in the same process: the line
``axles=K wall_per_passage_vs_single=<r> whole_passages=<w>`` is the bogie member's cost per passage over the
single wheel's, from the shared run-in (where the bogie still runs its spacing past the section) and whole.

Each rate is the fastest of ``--repeats`` launches (3). Compile time is shown apart (the first launch of the
kernel). The last line reads
``members=1000 passages_per_s=<x> reference_passages_per_s=<y> compile_s=<z>``.
"""

import argparse
import dataclasses
import os
import time

import numpy as np

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def rates(engine, members, rows, counts, share_run_in=None, repeats=3):
    """{n: passages per second} of n copies of the first member: the fastest of ``repeats`` launches, each timed
    after a launch that warms its buffers (on a shared machine one launch moves by a factor of two with the load;
    the fastest is the kernel's cost). ``share_run_in``: the engine's default, from the shared run-in; False: the
    whole passage."""
    rate = {}
    for n in counts:
        many = np.repeat(members, n, axis=0)
        engine.run(many, rows, record=False, share_run_in=share_run_in)  # warm the buffers of this size
        walls = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            engine.run(many, rows, record=False, share_run_in=share_run_in)
            walls.append(time.perf_counter() - t0)
        rate[n] = n / min(walls)
        print(
            f"members={n:5d} wall_s={min(walls):.3f} passages_per_s={rate[n]:.1f}"
            + (" (whole passages)" if share_run_in is False else "")
        )
    return rate


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "auto"))
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--reference-passages", type=int, default=2)
    parser.add_argument("--members", type=int, nargs="+", default=[1, 10, 100, 1000])
    parser.add_argument("--axles", type=int, default=1, choices=(1, 2, 3))
    parser.add_argument("--axle-spacing-m", type=float, default=2.5)
    parser.add_argument("--suspension", default="bogie", choices=("bogie", "independent"))
    parser.add_argument("--repeats", type=int, default=3, help="launches timed per figure, the fastest kept")
    args = parser.parse_args()

    from diffwear_ti.engine.backend import init_taichi

    backend = init_taichi(args.arch, threads=args.threads)
    from diffwear_ti import preset
    from diffwear_ti.contact.reference import run_reference_passage
    from diffwear_ti.engine import layouts, member_rows
    from diffwear_ti.engine.host import DynamicsEngine

    config = preset()
    veh = config.vehicle("passenger_loco")
    t0 = time.perf_counter()
    engine = DynamicsEngine(config)
    setup_s = time.perf_counter() - t0
    members, rows = engine.build([(veh, None, None)])
    print(
        f"backend={backend} modes={engine.basis.n_modes} steps_per_passage={int(members[0, layouts.MEMBER.n_steps])} "
        f"track_setup_s={setup_s:.2f}"
    )
    t0 = time.perf_counter()
    engine.run(members, rows, record=False)  # first launch: compiles
    compile_s = time.perf_counter() - t0
    rate = rates(engine, members, rows, args.members, repeats=args.repeats)
    if args.axles > 1:
        bogie = dataclasses.replace(
            veh, axles=args.axles, axle_spacing_m=args.axle_spacing_m, suspension=args.suspension
        )
        layout = member_rows.axle_layout(bogie)  # the frame at the vehicle keys' defaults
        bogies = np.array([member_rows.with_axles(members[0], layout, engine.dt_s)])
        t0 = time.perf_counter()
        engine.run(bogies, rows, record=False)  # the bogie's kernel compiles
        print(
            f"axles={args.axles} compile_s={time.perf_counter() - t0:.2f} "
            f"steps_per_passage={int(bogies[0, layouts.MEMBER.n_steps])}"
        )
        bogie_rate = rates(engine, bogies, rows, args.members, repeats=args.repeats)
        # the whole passages too: from the shared run-in the bogie runs its spacing further past the section
        whole, whole_bogie = (
            rates(engine, m, rows, args.members, share_run_in=False, repeats=args.repeats) for m in (members, bogies)
        )
        for n in args.members:
            print(
                f"members={n:5d} axles={args.axles} wall_per_passage_vs_single={rate[n] / bogie_rate[n]:.2f} "
                f"whole_passages={whole[n] / whole_bogie[n]:.2f}"
            )
    t0 = time.perf_counter()
    for _ in range(args.reference_passages):
        run_reference_passage(
            engine.track,
            members[0],
            rows[0],
            engine.section.row_x0_m,
            engine.section.grid_spacing_m,
            engine.dt_s,
            record_every=10,
        )
    ref_rate = args.reference_passages / (time.perf_counter() - t0)
    print(f"reference (float64 FE Newmark, one passage at a time): passages_per_s={ref_rate:.2f}")
    last = max(args.members)
    print(
        f"members={last} passages_per_s={rate[last]:.1f} reference_passages_per_s={ref_rate:.2f} "
        f"compile_s={compile_s:.2f}"
    )


if __name__ == "__main__":
    main()
