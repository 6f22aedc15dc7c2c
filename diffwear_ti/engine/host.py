"""DynamicsEngine: the host of the ensemble kernel. It builds the track's modes once, checks an ensemble of
passages (launch_checks), starts them from their shared run-ins (run_in), launches the kernel (launch) and reads
its results back."""

from dataclasses import dataclass

import numpy as np
import taichi as ti

from ..config.study_config import Config
from . import launch_checks, member_rows, section_grid
from .backend import KernelArrays, LaunchClock, taichi_settings
from .bogie_frame import FRAME_STATE_COLUMNS
from .co_running import CoRunningTrack
from .fatigue_stage import FI_ROWS
from .kernel import sum_wear_rows
from .launch import KernelLauncher
from .launch_checks import LaunchLimits
from .layouts import MEMBER, RECORD, WHEEL_STATE
from .run_in import RunInCache
from .state import SUMMARY, modal_columns
from .track import TrackModel


@dataclass
class EnsembleResult:
    """Histories (members x records) per channel when recorded, per-member summaries over the section, and
    (with hardness) every member's wear row, m per passage: ``wear`` copies it to the host on first use,
    ``wear_buffer`` is the device array :meth:`DynamicsEngine.sum_wear` reads."""

    records: dict
    summary: dict
    wear_buffer: object = None
    _wear: np.ndarray = None
    damage_buffer: object = None
    fi_surface_buffer: object = None

    @property
    def wear(self):
        """members x section points (valid until the engine's next run, which reuses the buffer)."""
        if self._wear is None and self.wear_buffer is not None:
            self._wear = KernelArrays.to_host(self.wear_buffer).reshape(len(self.summary["steps"]), -1)
        return self._wear

    @property
    def fi_surface(self):
        """With the fatigue on, members x yield laws (physics.plasticity.YIELD_LAWS) x section points: each
        member's largest surface fatigue index at each point its contact centre passed (fatigue_stage.NOT_REACHED
        elsewhere), -; None without it."""
        if self.fi_surface_buffer is None:
            return None
        return KernelArrays.to_host(self.fi_surface_buffer).reshape(len(self.summary["steps"]), FI_ROWS, -1)

    @property
    def damage(self):
        """With the fatigue on, members x section points: each member's T-gamma damage of one passage, -."""
        if self.damage_buffer is None:
            return None
        return KernelArrays.to_host(self.damage_buffer).reshape(len(self.summary["steps"]), -1)


def per_wheel(records, n_members, axles):
    """The records' channels as members x records, or with several wheels members x wheels x records (leading
    wheel first)."""
    if axles == 1:
        return records
    return {name: value.reshape(n_members, axles, -1) for name, value in records.items()}


class DynamicsEngine:
    """Builds the track once and integrates ensembles of passages on it: the launch checks
    (:mod:`~diffwear_ti.engine.launch_checks`), the shared run-in (:mod:`~diffwear_ti.engine.run_in`) and the
    launch (:mod:`~diffwear_ti.engine.launch`) composed.

    Taichi must be initialised first (:func:`diffwear_ti.engine.backend.init_taichi`). The mode data live in
    Taichi ndarrays made once; the kernel takes ndarrays, so it compiles once per set of model options
    whatever the ensemble size, and changing only values never recompiles.
    """

    def __init__(self, config: Config, track=None, cutoff_hz=None):
        if taichi_settings() is None:
            raise RuntimeError("Taichi is not initialised: call diffwear_ti.engine.backend.init_taichi() first")
        self.config = config
        self.dt_s = config.numerics.time_step_s
        if track is None:
            track = TrackModel(config.rail, config.track, config.numerics)
            if config.numerics.track_model == "co_running":
                track = CoRunningTrack(track)
        self.track = track
        self.section = section_grid.SectionGeometry.from_config(config, self.track.length_m)
        self.basis = self.track.modes(cutoff_hz)
        self.launcher = KernelLauncher(config, self.track, self.basis, self.section, self.dt_s, KernelArrays())
        self.limits = LaunchLimits(
            row_points=self.section.row_points,
            section_points=self.section.n_points,
            dt_s=self.dt_s,
            track_length_m=self.track.length_m,
            sleeper_spacing_m=self.track.spacing_m,
            max_wheel_load_n=self.track.max_wheel_load_n,
            cutoff_hz=self.basis.cutoff_hz,
            n_modes=self.basis.n_modes,
            mu_max=self.launcher.limit_mu_max,
        )
        self.clock = LaunchClock()
        self.run_ins = RunInCache(self.launcher, self.clock)

    def check_members(self, members, rows):
        """The checked (members, rows) of a launch (launch_checks.check_members)."""
        return launch_checks.check_members(members, rows, self.limits)

    def check_time_step(self, vehicles):
        for v in vehicles:
            member_rows.check_stable_step(self.config, v, v.name)

    # ---- the run
    def run(
        self,
        members,
        rows,
        record_every: int = 1,
        record: bool = True,
        hardness_hv=None,
        share_run_in=None,
        wear_scale=None,
    ) -> EnsembleResult:
        """Integrate every member; returns histories (if ``record``) and per-member summaries.

        Members of several wheels on one rail (``MEMBER.axles`` > 1, one count a launch) record each wheel
        (members x wheels x records), and their summaries and wear rows are the member's, over all its wheels.

        hardness_hv: (n_variants, section points) hardness rows, HV. When given, every member also
        wears its own row of the section grid (``result.wear``, m per passage), with the hardness of
        its variant (``MEMBER.variant``) and the options of ``config.wear``.
        share_run_in: start members from the shared run-in state (default: when not recording); the
        records of a shared member begin where its run-in ends.
        wear_scale: (n_variants, section points) factor on the wear coefficient (weld metal, k(H) law); None
        or all ones leaves the wear law as it is, bit for bit. With ``fatigue.enabled`` and the wear, every member
        also gets rows of T-gamma damage and surface fatigue index (``result.damage``, ``result.fi_surface``).
        """
        members, rows = self.check_members(members, rows)
        launch_checks.check_record_every(record_every)
        axles = launch_checks.launch_axles(members, self.launcher.config_switches, self.config.numerics.track_model)
        wear_on = hardness_hv is not None
        n_sec = self.section.n_points
        hardness_hv = launch_checks.check_hardness(hardness_hv, members, n_sec) if wear_on else np.ones((1, n_sec))
        scaled = wear_scale is not None and not np.all(np.asarray(wear_scale) == 1.0)
        wear_scale = launch_checks.check_wear_scale(wear_scale, hardness_hv) if scaled else np.ones((1, 2))
        share = (not record) if share_run_in is None else bool(share_run_in)
        stops = np.array([member_rows.run_in_store_step(mem, self.section.row_x0_m, self.dt_s) for mem in members])
        share = share and bool(np.all(stops > 0))  # every member starts before the rows' first point
        arrays = self.launcher.arrays
        hardness_row, wear_row = hardness_hv.ravel(), wear_scale.ravel()
        variants = (arrays.upload_unchanged("hardness", hardness_row), arrays.upload_unchanged("wear_scale", wear_row))
        variants += (n_sec, wear_on)
        framed = bool(members[0, MEMBER.framed])
        switch = self.launcher.switches(scaled, axles, framed)
        fatigue_on = wear_on and switch.fatigue
        state, zeta = np.zeros((members.shape[0] * axles, WHEEL_STATE.count)), None
        frame = np.zeros((members.shape[0], FRAME_STATE_COLUMNS) if framed else (1, 1))
        if share:
            members, state, zeta, frame = self.run_ins.start(members, rows, stops, variants, switch)
        n = members.shape[0]
        n_record = int(members[:, MEMBER.n_steps].max()) // record_every + 1 if record else 0
        launch_checks.check_record_count(n * axles, n_record)
        out = self._output_tables(n, axles, n_record, wear_on, fatigue_on, zeta, state, frame)
        with self.clock.launch("dynamics"):
            self.launcher.launch(members, rows, out, variants, record_every, share, switch, recording=record)
            ti.sync()
        return EnsembleResult(
            records=per_wheel(RECORD.unpack(arrays.to_host(out["record_table"])), n, axles) if record else {},
            summary=SUMMARY.unpack(arrays.to_host(out["summary_table"])),
            wear_buffer=out["wear_table"] if wear_on else None,
            damage_buffer=out["damage_table"] if fatigue_on else None,
            fi_surface_buffer=out["fi_surface_table"] if fatigue_on else None,
        )

    def _output_tables(self, n, axles, n_record, wear_on, fatigue_on, zeta, state, frame) -> dict:
        """The launch's state and output tables by the kernel's names: the modal state (zero, or the run-ins'
        ``zeta``), the wheels' and the frame's state, the records (NaN until written; ``n_record`` a wheel, none
        where 0), the summaries and the section rows of wear and fatigue."""
        arrays = self.launcher.arrays
        records = arrays.buffer("records", (n * axles, max(n_record, 1), RECORD.count))
        if n_record:
            records.fill(np.nan)
        wear, damage, fi_surface = self.launcher.section_buffers(n * self.section.n_points, wear_on, fatigue_on)
        if zeta is None:
            modal = arrays.buffer("modal", (n * self.basis.n_modes * modal_columns(axles),))
        else:
            modal = arrays.upload("modal", self.launcher.modal_from_zeta(zeta, axles))
        return {
            "modal_state": modal,
            "wheel_state": arrays.upload("state", state),
            "record_table": records,
            "summary_table": arrays.buffer("summary", (n, SUMMARY.count)),
            "wear_table": wear,
            "damage_table": damage,
            "fi_surface_table": fi_surface,
            "frame_state": arrays.upload("frame_state", frame),
        }

    def sum_wear(self, result: "EnsembleResult", member_index, weight, rows=None):
        """Per group, the weighted sum of its members' wear rows (fixed order, bit-reproducible).

        member_index: (n_groups, k) int, -1 for none; weight: (n_groups, k) passages each member stands for;
        rows: another members x points device table to sum the same way (``result.damage_buffer``).
        """
        member_index = np.ascontiguousarray(member_index, dtype=np.int32)
        weight = np.ascontiguousarray(weight, dtype=np.float64)
        if member_index.shape != weight.shape or member_index.ndim != 2:
            raise ValueError("member_index, weight: need the same 2D shape")
        arrays = self.launcher.arrays
        total = arrays.buffer("sum_total", (member_index.shape[0], self.section.n_points))
        with self.clock.launch("sum_wear"):
            sum_wear_rows(
                result.wear_buffer if rows is None else rows,
                arrays.upload("sum_index", member_index, np.int32),
                arrays.upload("sum_weight", weight),
                total,
            )
            return arrays.to_host(total)

    # ---- convenience: members and rows from vehicles and profiles
    def flat_profile(self):
        return np.zeros(self.section.n_points)

    def build(self, cases):
        """members, rows for a list of (vehicle, profile_m or None, friction or None[, variant]) cases, one row each."""
        members, rows = [], []
        for k, case in enumerate(cases):
            vehicle, profile, mu = case[:3]
            variant = case[3] if len(case) > 3 else 0
            prof = self.flat_profile() if profile is None else profile
            rows.append(section_grid.contact_row(prof, self.config, vehicle, self.section))
            members.append(member_rows.member_parameters(self.config, vehicle, self.section, self.dt_s, k, mu, variant))
        self.check_time_step([c[0] for c in cases])
        return np.array(members), np.array(rows)
