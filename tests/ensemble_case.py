"""A reproducible mixed ensemble (speeds, torques, traction modes, irregularities), shared by the
ensemble tests and the worker process that runs it on another thread count or backend."""

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from diffwear_ti.engine import layouts, member_rows, section_grid
from diffwear_ti.physics import profiles


def make_ensemble(engine, n_members=60, seed=7):
    """``n_members`` passages: every traction mode (k % 4) on every profile kind (k % 3: a dip, a cosine, flat),
    with drawn speeds, torques, creepages and friction. 60 members hold each of the 12 pairs 5 times and put
    members of unequal length (speeds) in every CPU thread's bin (member_rows.thread_bins), which is all that the
    comparisons of thread counts, layouts and backends need (200 members checked the same, at 3x the cost)."""
    rng = np.random.default_rng(seed)
    config = engine.config
    x = engine.section.section_x()
    members, rows = [], []
    modes = ("constant_torque", "constant_power", "constant_creepage", "free_wheel")
    for k in range(n_members):
        base = config.vehicles[k % len(config.vehicles)]
        vehicle = dataclasses.replace(
            base,
            speed_km_h=float(rng.uniform(60, 160)),
            tractive_torque_n_m=float(rng.uniform(1000, 7000)),
            traction_mode=modes[k % 4],
            creepage=float(rng.uniform(5e-4, 2e-3)),
        )
        kind = k % 3
        if kind == 0:
            profile = profiles.dipped_weld(
                x, engine.section.weld_m, float(rng.uniform(2e-3, 1.5e-2)), float(rng.uniform(0.2, 0.6))
            )
        elif kind == 1:
            profile = profiles.cosine_irregularity(
                x,
                float(rng.uniform(0.3, 0.7)) + engine.section.start_m,
                float(rng.uniform(0.05, 0.3)),
                float(rng.uniform(-2e-4, 2e-4)),
            )
        else:
            profile = np.zeros_like(x)
        rows.append(section_grid.contact_row(profile, config, vehicle, engine.section))
        members.append(
            member_rows.member_parameters(
                config, vehicle, engine.section, engine.dt_s, k, float(rng.uniform(0.2, 0.45))
            )
        )
    return np.array(members), np.array(rows)


def ensemble_hardness(engine):
    x = engine.section.section_x()
    return np.stack(
        [profiles.weld_repair_hardness(x, 274.0, lam, 120.0, engine.section.weld_m, 0.03) for lam in (0.02, 0.05, 0.07)]
    )


def short_weld_study():
    """Two weld repairs for 2 MGT: the study path (contact-row kernel, shared run-in, per-vehicle filter)."""
    from diffwear_ti import Study, Variant, preset

    variants = (
        Variant(name="l30", hardness_model="weld_repair", variation_length_m=0.03, magnitude_hv=140.0),
        Variant(name="l70", hardness_model="weld_repair", variation_length_m=0.07, magnitude_hv=140.0),
    )
    return preset().replace(variants=variants, study=Study(total_mgt=2.0))


def ensemble_groups(members):
    """Members as variants 0..2 by their index (the same as their P_VARIANT), with unequal weights."""
    members[:, layouts.MEMBER.variant] = np.arange(members.shape[0]) % 3
    index = np.full((3, (members.shape[0] + 2) // 3), -1, dtype=np.int32)
    weight = np.zeros(index.shape)
    for k in range(members.shape[0]):
        index[k % 3, k // 3] = k
        weight[k % 3, k // 3] = 1000.0 + k
    return index, weight


def run_worker(out, threads, arch="cpu"):
    """This file's worker in its own process (Taichi on ``arch`` with ``threads``), writing ``out`` (.npz); the
    tests and the project root on its path, so that it finds the package in a plain checkout too."""
    here = Path(__file__).resolve().parent
    path = os.pathsep.join(p for p in (str(here), str(here.parent), os.environ.get("PYTHONPATH", "")) if p)
    subprocess.run(
        [sys.executable, str(here / "ensemble_case.py"), str(threads), str(out), arch],
        check=True,
        env=dict(os.environ, PYTHONPATH=path),
        cwd=str(here),
    )
    return np.load(out)


if __name__ == "__main__":  # worker: python ensemble_case.py THREADS OUT.npz [ARCH]
    from diffwear_ti import preset
    from diffwear_ti.engine.backend import init_taichi

    init_taichi(sys.argv[3] if len(sys.argv) > 3 else "cpu", threads=int(sys.argv[1]))
    from diffwear_ti.engine.host import DynamicsEngine

    eng = DynamicsEngine(preset())
    members, rows = make_ensemble(eng)
    result = eng.run(members, rows, record_every=25)
    groups = ensemble_groups(members)
    worn = eng.run(members, rows, record=False, hardness_hv=ensemble_hardness(eng))
    total = eng.sum_wear(worn, *groups)
    from diffwear_ti.study.run import run_study

    study = run_study(short_weld_study())
    np.savez(sys.argv[2], wear=worn.wear, total=total, study_profiles=study.profiles_m, **result.records)
