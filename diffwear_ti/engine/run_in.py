"""The shared run-in: every passage of a vehicle type with the same parameters sees the same flat rail, up to a
constant height, until the contact row's first point. That stretch is integrated once per distinct parameter set
and kept for later calls; each member then starts from the stored state (equal to the full run to rounding)."""

import numpy as np

from .bogie_frame import FRAME_STATE_COLUMNS, level_frame_state
from .contact_rows import ContactRows
from .layouts import CONTACT_ROW, MEMBER, RECORD, WHEEL_STATE
from .state import SUMMARY, modal_columns


def run_in_key(member, first_point):
    """The cache key of a member's run-in: its parameters up to the run-in's end (row, variant and first step
    cleared) and the level of its contact row's first point (its height channels cleared)."""
    approach = member.copy()
    approach[[MEMBER.row, MEMBER.variant, MEMBER.first_step]] = 0.0
    level = first_point.copy()
    level[[CONTACT_ROW.zc_m, CONTACT_ROW.height_m, CONTACT_ROW.height_integral_m2]] = 0.0
    return approach.tobytes(), level.tobytes()


def launch_kind(member):
    """What a member's launch runs (its axle count and suspension): a wear step runs one launch of each."""
    return float(member[MEMBER.axles]), float(member[MEMBER.framed])


class RunInCache:
    """The run-ins integrated so far, {key: (wheel state, zeta)}, and the launch that integrates the missing."""

    def __init__(self, launcher, clock):
        self.launcher = launcher
        self.clock = clock
        self.states = {}

    def __len__(self):
        return len(self.states)

    def clear(self):
        self.states.clear()

    def start(self, members, rows, stops, variants, switch):
        """Members that start from the shared run-in state: (members with first_step set, their wheel states,
        their zeta, their frame state). Run-ins not yet in the cache are integrated first, in one launch of the
        members' kernel (``variants`` and ``switch``: that launch's); ``stops``: each member's run-in store step."""
        all_first = rows.first_points if isinstance(rows, ContactRows) else rows[:, :, 0]
        first_points = all_first[members[:, MEMBER.row].astype(int)]
        keys = []
        for mem, stop, point in zip(members, stops, first_points):
            approach = mem.copy()
            approach[MEMBER.n_steps] = stop
            keys.append(run_in_key(approach, point))
        missing = sorted(set(keys) - set(self.states))
        if missing:
            with self.clock.launch("run_in"):
                self._integrate(missing, variants, switch)
        used, launch = set(keys), launch_kind(members[0])
        for k in list(self.states):  # keep what this call used (a deterministic study reuses all), and the
            stored_launch = launch_kind(np.frombuffer(k[0], dtype=np.float64))  # run-ins of a step's other launches
            if k not in used and stored_launch == launch:
                del self.states[k]
        axles = switch.axles
        state = np.empty((members.shape[0], axles, WHEEL_STATE.count))
        zeta = np.empty((members.shape[0], self.launcher.basis.n_modes, 2))
        frame = np.empty((members.shape[0], self.states[keys[0]][2].size))
        for i, key in enumerate(keys):
            state[i], zeta[i], frame[i] = self.states[key]
        # the run-in saw the rail at height 0, the member sees the section's first point's level
        level = first_points[:, CONTACT_ROW.zc_m]
        state[:, :, WHEEL_STATE.wheel_displacement_m] -= level[:, None]
        state = state.reshape(-1, WHEEL_STATE.count)
        if switch.framed:
            frame = level_frame_state(frame, level)
        members = members.copy()
        members[:, MEMBER.first_step] = stops
        return members, state, zeta, frame

    def _integrate(self, keys, variants, switch):
        launcher = self.launcher
        approaches = np.array([np.frombuffer(a, dtype=np.float64) for a, _ in keys])
        levels = np.array([np.frombuffer(lv, dtype=np.float64) for _, lv in keys])
        approaches[:, MEMBER.row] = np.arange(len(keys))
        flat_rows = np.repeat(levels[:, :, None], 2, axis=2)  # the rail beyond the section: one level
        n = len(keys)
        buffer = launcher.arrays.buffer
        axles = switch.axles
        state = buffer("run_in_state", (n * axles, WHEEL_STATE.count))
        modal = buffer("run_in_modal", (n * launcher.basis.n_modes * modal_columns(axles),))
        # the rows beyond the section hold two points, and so do the (empty) wear rows
        wear, damage, fi_surface = launcher.section_buffers(2 * n, True, True, prefix="run_in_")
        records = buffer("run_in_records", (1, 1, RECORD.count))
        out = {
            "modal_state": modal,
            "wheel_state": state,
            "record_table": records,
            "summary_table": buffer("run_in_summary", (n, SUMMARY.count)),
            "wear_table": wear,
            "damage_table": damage,
            "fi_surface_table": fi_surface,
            "frame_state": buffer("run_in_frame_state", (n, FRAME_STATE_COLUMNS) if switch.framed else (1, 1)),
        }
        hardness, wear_scale, _, wear_on = variants
        launcher.launch(
            approaches,
            flat_rows,
            out,
            (hardness, wear_scale, 2, wear_on),
            record_every=1,
            from_state=False,
            switch=switch,
            recording=False,
            prefix="run_in_",
        )
        states = launcher.arrays.to_host(state).reshape(n, axles, WHEEL_STATE.count)
        zetas = launcher.zeta_from_modal(launcher.arrays.to_host(modal), n, axles)
        frames = launcher.arrays.to_host(out["frame_state"])
        for i, key in enumerate(keys):
            self.states[key] = (states[i], zetas[i], frames[i if switch.framed else 0])
