"""Benchmark of the dynamics engine: passages per second of the paper's passenger loco
(run-in plus the 1 m wear section) at 1, 10, 100 and 1000 members, against the float64 reference.

    python studies/bench_dynamics.py [--arch cpu|cuda|auto] [--threads N] [--reference-passages K]

Compile time is shown apart (the first launch of the kernel). The last line reads
``members=1000 passages_per_s=<x> reference_passages_per_s=<y> compile_s=<z>``.
"""

import argparse
import os
import time

import numpy as np

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "auto"))
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--reference-passages", type=int, default=2)
    parser.add_argument("--members", type=int, nargs="+", default=[1, 10, 100, 1000])
    args = parser.parse_args()

    from diffwear_ti.engine.backend import init_taichi

    backend = init_taichi(args.arch, threads=args.threads)
    from diffwear_ti import preset
    from diffwear_ti.contact.reference import run_reference_passage
    from diffwear_ti.engine import layouts
    from diffwear_ti.engine.host import DynamicsEngine

    config = preset()
    veh = config.vehicle("passenger_loco")
    t0 = time.perf_counter()
    engine = DynamicsEngine(config)
    setup_s = time.perf_counter() - t0
    members, rows = engine.build([(veh, None, None)])
    print(f"backend={backend} modes={engine.basis.n_modes} steps_per_passage={int(members[0, layouts.MEMBER.n_steps])} "
          f"track_setup_s={setup_s:.2f}")
    t0 = time.perf_counter()
    engine.run(members, rows, record=False)  # first launch: compiles
    compile_s = time.perf_counter() - t0
    rate = {}
    for n in args.members:
        many = np.repeat(members, n, axis=0)
        engine.run(many, rows, record=False)  # warm the buffers of this size
        t0 = time.perf_counter()
        engine.run(many, rows, record=False)
        wall = time.perf_counter() - t0
        rate[n] = n / wall
        print(f"members={n:5d} wall_s={wall:.3f} passages_per_s={rate[n]:.1f}")
    t0 = time.perf_counter()
    for _ in range(args.reference_passages):
        run_reference_passage(engine.track, members[0], rows[0], engine.section.row_x0_m,
                              engine.section.grid_spacing_m, engine.dt_s, record_every=10)
    ref_rate = args.reference_passages / (time.perf_counter() - t0)
    print(f"reference (float64 FE Newmark, one passage at a time): passages_per_s={ref_rate:.2f}")
    last = max(args.members)
    print(f"members={last} passages_per_s={rate[last]:.1f} reference_passages_per_s={ref_rate:.2f} "
          f"compile_s={compile_s:.2f}")


if __name__ == "__main__":
    main()
