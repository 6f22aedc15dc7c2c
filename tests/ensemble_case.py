"""A reproducible mixed ensemble (speeds, torques, traction modes, irregularities), shared by the
ensemble test and its single-thread worker process."""

import dataclasses
import sys

import numpy as np

from diffwear_ti import passage as ps
from diffwear_ti.physics import profiles


def make_ensemble(engine, n_members=200, seed=7):
    rng = np.random.default_rng(seed)
    config = engine.config
    x = engine.section.section_x()
    members, rows = [], []
    modes = ("constant_torque", "constant_power", "constant_creepage", "free_wheel")
    for k in range(n_members):
        base = config.vehicles[k % len(config.vehicles)]
        vehicle = dataclasses.replace(
            base, speed_km_h=float(rng.uniform(60, 160)), tractive_torque_n_m=float(rng.uniform(1000, 7000)),
            traction_mode=modes[k % 4], creepage=float(rng.uniform(5e-4, 2e-3)))
        kind = k % 3
        if kind == 0:
            profile = profiles.dipped_weld(x, engine.section.weld_m, float(rng.uniform(2e-3, 1.5e-2)),
                                           float(rng.uniform(0.2, 0.6)))
        elif kind == 1:
            profile = profiles.cosine_irregularity(x, float(rng.uniform(0.3, 0.7)) + engine.section.start_m,
                                                   float(rng.uniform(0.05, 0.3)), float(rng.uniform(-2e-4, 2e-4)))
        else:
            profile = np.zeros_like(x)
        rows.append(ps.contact_row(profile, config, vehicle, engine.section))
        members.append(ps.member_parameters(config, vehicle, engine.section, engine.dt_s, k,
                                            float(rng.uniform(0.2, 0.45))))
    return np.array(members), np.array(rows)


if __name__ == "__main__":  # worker: python ensemble_case.py THREADS OUT.npz
    from diffwear_ti import preset
    from diffwear_ti.backend import init_taichi

    init_taichi("cpu", threads=int(sys.argv[1]))
    from diffwear_ti.dynamics import DynamicsEngine

    eng = DynamicsEngine(preset())
    members, rows = make_ensemble(eng)
    result = eng.run(members, rows, record_every=25)
    np.savez(sys.argv[2], **result.records)
