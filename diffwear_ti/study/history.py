"""The run so far, step by step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.fatigue import damage_index_after_step
from ..results.result import FATIGUE_ARRAYS, FI_SURFACE_ARRAYS, StudyResult
from ..results.schema import DIAGNOSTIC_NAMES, METRIC_NAMES


@dataclass
class History:
    """The run so far: step 0 is the initial state; per completed step its MGT, profile, wear increment,
    metrics and diagnostics; with the fatigue on (``fatigue`` not None), per step its ``FATIGUE_ARRAYS``, lists by
    name (the damage index from step 0, the others per wear step)."""

    mgt: list
    profiles: list
    wear: list
    metric_rows: list
    diag_rows: list
    fatigue: dict = None

    @classmethod
    def initial(cls, study):
        profile = study.initial_profile_m.copy()
        fatigue = None
        if study.config.fatigue.enabled:
            fatigue = {name: [] for name in FATIGUE_ARRAYS}
            fatigue["rcf_damage_index"].append(np.zeros_like(profile))
        return cls([0.0], [profile], [], [study.profile_metrics(profile, study.initial_profile_m)], [], fatigue)

    @property
    def steps(self) -> int:
        return len(self.wear)

    def append(self, mgt, profile, increment, metrics_row, diag):
        self.mgt.append(mgt)
        self.profiles.append(profile)
        self.wear.append(increment)
        self.metric_rows.append(metrics_row)
        self.diag_rows.append(diag)

    def append_fatigue(self, step_fatigue, step_mgt, increment_m, initiation_depth_m):
        """A wear step's fatigue (WearStudy.fatigue_per_mgt) after its MGT: the damage index updated with its
        damage (per MGT times the step's MGT) and its wear depth ``increment_m`` (physics.fatigue
        damage_index_after_step)."""
        index = damage_index_after_step(
            self.fatigue["rcf_damage_index"][-1],
            step_fatigue["damage_per_mgt"] * step_mgt,
            increment_m,
            initiation_depth_m,
        )
        self.fatigue["rcf_damage_index"].append(index)
        self.fatigue["rcf_damage_per_mgt"].append(step_fatigue["damage_per_mgt"])
        for name, fi in zip(FI_SURFACE_ARRAYS, step_fatigue["fi_surface_max"]):
            self.fatigue[name].append(fi)

    def fatigue_arrays(self, nv, n):
        """name -> array of the fatigue's lists ({} without the fatigue)."""
        if self.fatigue is None:
            return {}
        return {k: np.array(v) if v else np.zeros((0, nv, n)) for k, v in self.fatigue.items()}

    def metric_arrays(self):
        """Metric name -> [step, variant], step 0 the initial state."""
        return {k: np.array([row[k] for row in self.metric_rows]) for k in METRIC_NAMES}

    def step_arrays(self, k):
        """Step k's arrays, as a checkpoint stores them (k from 1)."""
        fatigue = (
            {}
            if self.fatigue is None
            else {n: rows[k if n == "rcf_damage_index" else k - 1] for n, rows in self.fatigue.items()}
        )
        return dict(
            mgt=np.array(self.mgt[k]),
            profile_m=self.profiles[k],
            wear_m=self.wear[k - 1],
            **{f"metric__{n}": v for n, v in self.metric_rows[k].items()},
            **{f"diagnostic__{n}": v for n, v in self.diag_rows[k - 1].items()},
            **fatigue,
        )

    def append_arrays(self, d):
        self.append(
            float(d["mgt"]),
            d["profile_m"].copy(),
            d["wear_m"].copy(),
            {n: d[f"metric__{n}"] for n in METRIC_NAMES},
            {n: d[f"diagnostic__{n}"] for n in DIAGNOSTIC_NAMES},
        )
        if self.fatigue is not None:
            for name in FATIGUE_ARRAYS:
                # a step checkpointed before the lower yield law's index was kept: not known (NaN)
                stored = d[name] if name in d else np.full_like(d[FI_SURFACE_ARRAYS[0]], np.nan)
                self.fatigue[name].append(stored.copy())

    def runaway_causes(self, n_variants: int):
        """Per variant, the code of its runaway cause so far (0: running; results.schema.RUNAWAY_CAUSES)."""
        return self.diag_rows[-1]["runaway_cause"].astype(int) if self.diag_rows else np.zeros(n_variants, int)

    def result(self, study, config) -> StudyResult:
        nv, n = len(config.variants), study.section.n_points
        return StudyResult(
            config=config,
            x_m=study.x_section_m,
            hardness_hv=study.hardness_hv,
            initial_profile_m=study.initial_profile_m,
            mgt=np.array(self.mgt),
            profiles_m=np.array(self.profiles),
            wear_m=np.array(self.wear) if self.wear else np.zeros((0, nv, n)),
            metrics=self.metric_arrays(),
            diagnostics={
                k: np.array([row[k] for row in self.diag_rows]) if self.diag_rows else np.zeros((0, nv))
                for k in DIAGNOSTIC_NAMES
            },
            timings=dict(study.timings),
            variant_configs=study.variant_configs,
            **self.fatigue_arrays(nv, n),
        )
