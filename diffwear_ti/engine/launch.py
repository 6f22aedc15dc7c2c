"""The launch of the ensemble kernel on one engine's track: the constant argument packs (the track's modes and the
model's tables, built once), the compile-time switches of a launch, the members' schedule over the threads, and
the per-launch packs and buffers."""

import numpy as np
import taichi as ti

from ..config.options import kernel_switches
from ..physics.equivalent_ellipse import transverse_table
from ..physics.hertz import contact_modulus_pa, kalker_tables
from ..physics.plasticity import limit_table_arrays, limit_tables
from ..physics.resolved_pressure import MODES, RELIEF_CELLS, SAMPLES, WEAR_ROWS, operator_table, wear_operator_table
from ..physics.wear import wear_law_row
from . import layouts, member_rows, section_grid
from .backend import held_interrupts
from .bogie_frame import vehicle_matrices
from .contact_rows import ContactRows
from .fatigue_stage import FI_ROWS
from .kernel import integrate
from .layouts import MEMBER
from .state import (
    ENGINE,
    MODAL_STATE,
    KernelState,
    KernelSwitches,
    LaunchCounts,
    MemberTables,
    ModelTables,
    SectionRows,
    TrackTables,
    modal_columns,
    modal_index,
)
from .track import nodal_shape_table


def engine_scalars(config, track, basis, section, dt_s, limit_mu_max):
    """The kernel's ``ENGINE`` row of one engine."""
    rail, plasticity, fatigue = config.rail, config.plasticity, config.fatigue
    return ENGINE.pack(
        dt_s=dt_s,
        row_x0_m=section.row_x0_m,
        row_dx_m=section.grid_spacing_m,
        element_length_m=track.element_length_m,
        shear_parameter=basis.shear_parameter,
        section_start_m=section.start_m,
        wear_start_m=section.start_m - section_grid.RUN_OUT_M,
        poisson_ratio=rail.poisson_ratio,
        shear_modulus_pa=rail.shear_modulus_pa,
        limit_mu_max=limit_mu_max,
        yield_intercept_pa=1e6 * plasticity.yield_intercept_mpa,
        yield_slope_pa_per_hv=1e6 * plasticity.yield_slope_mpa_per_hv,
        yield_standard_error_pa=1e6 * plasticity.yield_standard_error_mpa,
        contact_modulus_pa=contact_modulus_pa(rail.youngs_modulus_pa, rail.poisson_ratio),
        tgamma_threshold_n=fatigue.tgamma_threshold_n,
        tgamma_peak_n=fatigue.tgamma_peak_n,
        tgamma_zero_n=fatigue.tgamma_zero_n,
        peak_damage_per_axle=fatigue.peak_damage_per_axle,
    )


class KernelLauncher:
    """Launches ``integrate`` on one engine's track. The constant packs are built once here; the kernel takes
    ndarrays, so it compiles once per switch set whatever the ensemble size.

    On the CPU each thread owns a bin of ``CPU_MEMBER_STRIDE`` iterations and the modal table holds a member's
    modes together; on a GPU each member is its own bin and the table holds members side by side
    (``member_fastest``). Neither choice changes a bit."""

    def __init__(self, config, track, basis, section, dt_s, arrays):
        self.arrays = arrays
        self.basis = basis
        self.track = track
        self.dt_s = dt_s
        self.element_length_m = track.element_length_m
        self._cross_cache = {}
        self.section = section
        self.config_switches = kernel_switches(config)
        self.limit_mu_max = float(limit_tables(float(config.rail.poisson_ratio)).mu[-1])
        residual = track.residual_compliance_blocks(basis)
        compliance = basis.step_compliance_blocks(dt_s) + residual
        self.compliance = arrays.constant(compliance.reshape(track.n_elements, 16))
        with held_interrupts():  # a pack half made by Ctrl-C prints a traceback as it is collected (launch)
            self.track_tables = TrackTables(
                mode_shapes=arrays.constant(nodal_shape_table(basis), vectors=True),
                step_coefficients=arrays.constant(basis.kernel_coefficients(dt_s).ravel()),
                residual_blocks=arrays.constant(residual.reshape(track.n_elements, 16)),
                compliance_blocks=self.compliance,
            )
            self.model_tables = self._model_tables(config, track, dt_s)
        cpu = arrays.on_cpu
        self.member_stride = layouts.CPU_MEMBER_STRIDE if cpu else 1
        self.cpu_threads = ti.lang.impl.current_cfg().cpu_max_num_threads if cpu else None
        self.member_fastest = not cpu  # the modal table's layout (modal_strides)

    def _model_tables(self, config, track, dt_s):
        """The model's constant pack: engine scalars, wear law, plasticity limits, contact and pressure tables
        (a table a switch leaves unread is a placeholder)."""
        constant, switch = self.arrays.constant, self.config_switches
        poisson = float(config.rail.poisson_ratio)
        first_yield, surface_yield, shakedown, aspect = (constant(t) for t in limit_table_arrays(poisson))
        short, long_ = kalker_tables(config.rail.poisson_ratio)
        transverse = transverse_table() if switch["non_hertzian"] else np.zeros((1, 2))
        pressure, wear_pressure = (
            constant(np.ascontiguousarray(table()) if switch["resolved_pressure"] else np.zeros((1, rows, cells)))
            for table, rows, cells in ((operator_table, MODES, SAMPLES), (wear_operator_table, WEAR_ROWS, RELIEF_CELLS))
        )
        scalars = engine_scalars(config, track, self.basis, self.section, dt_s, self.limit_mu_max)
        return ModelTables(
            engine_scalars=constant(scalars),
            wear_law=constant(wear_law_row(config.wear)),
            first_yield=first_yield,
            surface_yield=surface_yield,
            shakedown=shakedown,
            aspect=aspect,
            transverse_heights=constant(transverse),
            kalker_short_table=constant(short),
            kalker_long_table=constant(long_),
            pressure_operator=pressure,
            wear_operator=wear_pressure,
        )

    def switches(self, scaled, axles=1, framed=False) -> KernelSwitches:
        """The kernel's compile-time switches of a launch: the config's (config.options.kernel_switches, by the
        same names) and the launch's own. Whether it wears and records is a launch value (:meth:`launch`), so a
        study's run-ins and steps and a recorded passage of the same model share one compiled kernel: a run-in
        ends before the section, where wear and plasticity begin, and its wear rows stay empty."""
        return KernelSwitches(
            member_fastest=self.member_fastest, scaled=scaled, axles=axles, framed=framed, **self.config_switches
        )

    def section_buffers(self, size, wear_on, fatigue_on, prefix=""):
        """The wear, damage and fatigue index tables of a launch (``size`` points where on, the fatigue index's
        ``size`` a yield law; two where off; ``prefix`` names the buffers)."""
        return tuple(
            self.arrays.buffer(prefix + name, (rows * size,) if on else (2,))
            for name, on, rows in (("wear", wear_on, 1), ("damage", fatigue_on, 1), ("fi_surface", fatigue_on, FI_ROWS))
        )

    def modal_from_zeta(self, zeta, axles=1):
        """The flat modal table (``MODAL_STATE``, state.modal_columns) of members x modes of ``axles`` wheels
        from their zeta (members x modes x (re, im))."""
        modal = np.zeros(zeta.shape[0] * zeta.shape[1] * modal_columns(axles))
        index = modal_index(zeta.shape[0], zeta.shape[1], self.member_fastest, axles)
        modal[index[..., MODAL_STATE.zeta_re]] = zeta[..., 0]
        modal[index[..., MODAL_STATE.zeta_im]] = zeta[..., 1]
        return modal

    def zeta_from_modal(self, modal, n, axles=1):
        """members x modes x (re, im) of the flat modal table of n members of ``axles`` wheels (modal_from_zeta's
        inverse)."""
        table = modal[modal_index(n, self.basis.n_modes, self.member_fastest, axles)]
        return np.stack([table[..., MODAL_STATE.zeta_re], table[..., MODAL_STATE.zeta_im]], axis=-1)

    def launch(self, members, rows, out, variants, record_every, from_state, switch, recording, prefix=""):
        """The one launch of the kernel. ``out``: the :class:`KernelState`'s tables as a dict; ``variants``:
        (hardness, wear_scale, section points, wear_on), the :class:`SectionRows`; ``recording``: whether the steps
        are recorded; ``prefix`` names the host-side buffers (the run-ins keep their own)."""
        device_rows = rows.device if isinstance(rows, ContactRows) else self.arrays.upload(prefix + "rows", rows)
        order, bins = self._schedule(members[:, MEMBER.n_steps] - members[:, MEMBER.first_step], prefix)
        hardness, wear_scale, n_sec, wear_on = variants
        # Ctrl-C inside an argument pack's construction would leave it half made, and its __del__ would print a
        # traceback: the per-launch packs are made with the interrupt held back to the end of the block
        with held_interrupts():
            cross, first_offset = self._residual_cross(members, switch.axles, prefix)
            launch_members = MemberTables(
                table=self.arrays.upload(prefix + "members", members),
                thread_order=order,
                thread_bins=bins,
                residual_cross=cross,
                cross_first_offset=first_offset,
                vehicle_matrices=self._vehicle_matrices(members, switch, prefix),
            )
            state = KernelState(**out)
            section = SectionRows(
                hardness_rows=hardness, wear_scale_rows=wear_scale, section_points=n_sec, wear_on=int(wear_on)
            )
            counts = LaunchCounts(
                member_stride=self.member_stride,
                record_interval=record_every,
                start_from_state=int(from_state),
                recording=int(recording),
            )
        integrate(launch_members, device_rows, self.track_tables, state, self.model_tables, section, counts, switch)

    def _vehicle_matrices(self, members, switch, prefix):
        """Each framed bogie's Newmark matrices (bogie_frame.vehicle_matrices), one zero row without a frame."""
        table = np.zeros((1, 1))
        if switch.framed:
            table = np.array([vehicle_matrices(member, switch.axles, self.dt_s) for member in members])
        return self.arrays.upload(prefix + "vehicle_matrices", table)

    def _residual_cross(self, members, axles, prefix):
        """The track's residual cross term between the contact points of the members' wheels (the element offsets
        their spacings can give, each a pair of wheels 1 to axles - 1 spacings apart) and the first offset."""
        if axles == 1:
            return self.arrays.upload(prefix + "residual_cross", np.zeros((1, 16))), 0
        apart = members[:, MEMBER.axle_spacing_m][:, None] * np.arange(1, axles) / self.element_length_m
        first, last = int(np.floor(apart.min())) - 1, int(np.ceil(apart.max())) + 1
        key = (first, last)
        if key not in self._cross_cache:
            self._cross_cache = {key: self.track.residual_cross_blocks(self.basis, max(first, 0), last)}
        return self.arrays.upload(prefix + "residual_cross", self._cross_cache[key]), max(first, 0)

    def _schedule(self, work, prefix):
        """The kernel's (order, bins) on the device (member_rows.thread_bins): one bin of equal work per CPU
        thread, one member per bin on a GPU."""
        order, bins = member_rows.thread_bins(work, self.cpu_threads or max(len(work), 1))
        return (
            self.arrays.upload(prefix + "order", order, np.int32),
            self.arrays.upload(prefix + "bins", bins, np.int32),
        )
