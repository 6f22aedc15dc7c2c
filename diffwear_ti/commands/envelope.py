"""``diffwear envelope [CONFIG]``: the acceptance envelope of the config's weld repair (its [envelope] table): per
Delta, the longest lambda within every limit through the service life, found by a scan and bisection rounds."""

import sys

from ..answers.envelope import scan_configs, search
from ..config.calibration import DRAWS_TABLE
from ..config.envelope import read_envelope, unread_service_life
from ..config.study_config import Config
from ..core.log import say
from ..report.envelope import plot_envelope, summary_lines, write_envelope_csv
from ..results.limits import acceptance_limits
from ..runs import runner
from ..runs.sweep import single_group
from ..runs.workflow import Workflow, check_resumable_rounds, config_text
from .configs import memory_limit_bytes, read_study, with_calibration
from .inputs import config_csv_files
from .run import interrupted


def cmd_envelope(
    config=None,
    out="diffwear_envelope",
    resume=False,
    overwrite=False,
    memory_limit_gb=None,
    calibration=None,
    arch="cpu",
    threads=None,
) -> int:
    """``diffwear envelope``: the envelope of ``config`` (a TOML file; None: the built-in default study and the
    default [envelope]) written to ``out``; the flags as ``diffwear envelope``'s; the exit status."""
    data, source = read_study(config)
    data, env = read_envelope(data, source, required=config is not None)
    data = with_calibration(data, source, calibration, config)
    draws = data.pop(DRAWS_TABLE, ())
    base_config = Config.from_dict(data, source=source)
    unread = unread_service_life(data, env)
    _, base, members, _ = scan_configs(base_config, env, draws, source=source)
    limit = memory_limit_bytes(memory_limit_gb)
    flow = Workflow(
        "envelope", out, config, [calibration, *config_csv_files(members)], resume, overwrite, arch, threads
    )
    estimate = runner.check(single_group(base, members), source, memory_limit_bytes=limit)
    text = config_text({**data, "envelope": env.to_dict()})
    flow.check(estimate, text)
    if resume:
        check_resumable_rounds(flow.checkpoint, members)
    backend = flow.start_taichi()
    flow.open(text, planned=["checkpoint"])
    say(
        f"{source}: envelope over {len(env.magnitudes_hv)} Delta, lambda {1e3 * env.min_variation_length_m:g}-"
        f"{1e3 * env.max_variation_length_m:g} mm to {1e3 * env.length_tolerance_m:g} mm, {env.service_life_mgt:g} "
        f"MGT; scan of {estimate.passages} passages; backend {backend}"
    )
    if unread:
        say(f"{source}: {unread}")

    def run_round(k, round_base, round_members, freeze):
        round_plan = single_group(round_base, round_members)
        if k > 0:  # the scan (round 0) was checked above; a bisection round runs new candidates
            runner.check(round_plan, source, memory_limit_bytes=limit)
        return runner.run(
            round_plan, checkpoint_dir=flow.checkpoint / f"round_{k:03d}", resume=resume, freeze=freeze, progress=True
        )

    try:
        lines, scan_result, _, stats = search(base_config, env, run_round, log=say, draws=draws)
        flow.write("scan_result.npz", scan_result.save)
        limits = acceptance_limits(members[0])
        paths = [flow.write("envelope.csv", lambda path: write_envelope_csv(lines, env, limits, path))]
        paths += flow.record(plot_envelope(lines, env, stats, flow.out))
    except KeyboardInterrupt:
        return interrupted(flow.checkpoint)
    except OSError as err:
        raise flow.write_error(err) from None
    say("wrote " + ", ".join(p.name for p in paths) + ", scan_result.npz")
    for line in summary_lines(lines, env, limits):
        print(line, file=sys.stderr)
    return 0
