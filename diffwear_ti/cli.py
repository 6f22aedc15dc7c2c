"""The ``diffwear`` command line.

    diffwear run [CONFIG.toml] [--out DIR] [--arch cpu|cuda|auto] [--threads N] [--resume]
    diffwear plot RESULT.npz [--out DIR]
    diffwear info

Exit status: 0 done, 2 a bad config (the message names the file and the key), 130 interrupted
(the completed wear steps are checkpointed: ``--resume`` continues).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .parameters import ParameterError, read_toml

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")

def default_study_data():
    """The built-in default study: the paper's Figure 14 case, lambda = 70 mm, Delta = 140 HV, mixed
    passenger and freight loco traffic, 50 MGT."""
    from .parameters import preset

    data = preset().to_dict()
    data["variant"] = [dict(name="weld_repair_lambda70_delta140", hardness_model="weld_repair",
                            variation_length_m=0.07, magnitude_hv=140.0, repair_length_m=0.03)]
    data["study"] = dict(total_mgt=50.0)
    return data


def cmd_run(args):
    from .backend import init_taichi
    from .figures import plot_all
    from .parameters import config_to_toml
    from .study import progress_bar
    from .sweep import expand, run_configs

    source = str(args.config) if args.config else "built-in default study"
    try:
        data = read_toml(args.config) if args.config else default_study_data()
        configs, _, _ = expand(data, source)  # validates every combination before anything runs
    except ParameterError as err:
        print(f"diffwear: error: {err}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    text = config_to_toml(configs[0]) if not data.get("sweep") else _config_with_sweep(configs[0], data)
    (out / "config.toml").write_text(text)
    backend = init_taichi(args.arch, threads=args.threads)
    print(f"diffwear: {source}: {len(configs)} variant(s), {configs[0].study.total_mgt:g} MGT, backend {backend}",
          file=sys.stderr)
    try:
        result = run_configs(data, source, checkpoint_dir=out / "checkpoint", resume=args.resume,
                             progress=progress_bar)
    except KeyboardInterrupt:
        print(f"\ndiffwear: interrupted; the completed wear steps are in {out / 'checkpoint'}: "
              f"run again with --resume to continue", file=sys.stderr)
        return 130
    except (ParameterError, ValueError) as err:
        print(f"\ndiffwear: error: {err}", file=sys.stderr)
        return 2
    sys.stderr.write("\n")
    result.save(out / "result.npz")
    paths = plot_all(result, out)
    t = result.timings
    print(f"diffwear: done in {t.get('wall_s', 0):.1f} s (kernels {t.get('kernel_s', 0):.1f} s); wrote "
          f"{out / 'result.npz'}, " + ", ".join(p.name for p in paths), file=sys.stderr)
    return 0


def _config_with_sweep(config, data):
    from .parameters import config_to_toml, _toml_value

    text = config_to_toml(config)
    lines = ["", "[sweep]"]
    for key, values in data["sweep"].items():
        lines.append(f'"{key}" = [{", ".join(_toml_value(v) for v in values)}]')
    return text + "\n".join(lines) + "\n"


def cmd_plot(args):
    from .figures import plot_all
    from .study import StudyResult

    result = StudyResult.load(args.result)
    out = Path(args.out) if args.out else Path(args.result).parent
    paths = plot_all(result, out)
    print("diffwear: wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)
    return 0


def cmd_info(args):
    import platform
    import shutil

    import numpy
    import taichi as ti

    from . import __version__
    from .backend import init_taichi

    backend = init_taichi(args.arch, threads=args.threads)
    driver = os.path.exists("/proc/driver/nvidia/version") or shutil.which("nvidia-smi") is not None
    try:
        built_with_cuda = bool(ti._lib.core.with_cuda())
    except Exception:  # pragma: no cover - private API moved
        built_with_cuda = False
    print(f"diffwear_ti {__version__}")
    print(f"python {platform.python_version()}, numpy {numpy.__version__}, taichi {ti.__version__}")
    print(f"backend in use: {backend} (asked for {args.arch}), cpu threads: {args.threads or os.cpu_count()}")
    print(f"gpu: NVIDIA driver {'found' if driver else 'not found'}; taichi built with CUDA: "
          f"{'yes' if built_with_cuda else 'no'}; in use: {'yes' if backend == 'cuda' else 'no'}")
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(prog="diffwear", description="Differential rail wear along the running surface.")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a study (default: the built-in Figure 14 case) and write its outputs")
    run.add_argument("config", nargs="?", help="study config (TOML); omitted: the built-in default study")
    run.add_argument("--out", default="diffwear_out", help="output folder (default: ./diffwear_out)")
    run.add_argument("--resume", action="store_true", help="continue from the checkpoint in --out")
    plot = sub.add_parser("plot", help="the figures and metrics.csv again from a saved result")
    plot.add_argument("result", help="result.npz written by 'diffwear run'")
    plot.add_argument("--out", default=None, help="output folder (default: the result's folder)")
    info = sub.add_parser("info", help="backend, threads, versions, whether a GPU is used")
    for p in (run, info):
        p.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "auto"))
        p.add_argument("--threads", type=int, default=None)
    args = parser.parse_args(argv)
    return {"run": cmd_run, "plot": cmd_plot, "info": cmd_info}[args.command](args)


if __name__ == "__main__":
    raise SystemExit(main())
