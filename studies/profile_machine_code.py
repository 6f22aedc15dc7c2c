"""Where the compiled kernels spend their time, instruction by instruction: a sampling profile of the weld study's
kernels (studies/bench_weld_study.py, Hertz contact, one thread) with their machine code beside it.

    python studies/profile_machine_code.py [--seconds 5] [--warmup 8] [--loops 8] [--keep DIR]

Needs Linux ``perf`` (software clock sampling is enough: no hardware counters), ``gdb`` (to read the compiled code
out of the running process; ptrace allowed) and ``objdump``. Taichi compiles its kernels into anonymous executable
memory that no profiler can name, so the script starts the study in a child process, samples it for ``--seconds``
once its kernels run (perf record), copies every anonymous executable mapping out of it (gdb), disassembles them
(objdump) and puts each sample on its instruction. It prints each compiled kernel's share of the samples in
compiled code, then its hottest loops (a backward jump and the code it closes, nested loops apart): the share of
the kernel's samples, the instruction count and mix, and what marks the loop's stage in the code: the divisions and
square roots, the atomic read-modify-write loops (``lock cmpxchg``), the calls (libm's pow, log), and a compare
with 16 (the wear stage's sub-intervals, physics.wear.WEAR_SUBINTERVALS). ``--keep DIR`` keeps the annotated
disassembly (address, samples, instruction) there.

The last line reads ``kernels=<n> samples=<s> compiled_share=<f>`` (the compiled kernels' share of all samples).
"""

import argparse
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
MARKERS = {
    "divisions": re.compile(r"^v?divs[sd]"),
    "square roots": re.compile(r"^v?sqrts[sd]"),
    "atomic updates": re.compile(r"^lock"),
    "calls": re.compile(r"^call"),
    "compares with 16": re.compile(r"^cmp\s+\$0x10,"),
}


def anonymous_executable_maps(pid):
    """(start, end) of the process's anonymous executable mappings: where Taichi's compiled kernels live."""
    out = []
    for line in Path(f"/proc/{pid}/maps").read_text().splitlines():
        fields = line.split()
        if len(fields) == 5 and fields[1] == "r-xp" and fields[3] == "00:00":
            start, end = (int(x, 16) for x in fields[0].split("-"))
            out.append((start, end))
    return out


def dump_code(pid, maps, work):
    """{start: path} of each mapping's bytes, read out of the running process."""
    paths = {}
    for start, end in maps:
        path = work / f"code_{start:x}.bin"
        command = ["gdb", "-p", str(pid), "-batch", "-ex", f"dump binary memory {path} {start:#x} {end:#x}"]
        subprocess.run(command, capture_output=True, text=True, timeout=120)
        if path.exists() and path.stat().st_size:
            paths[start] = path
    return paths


def disassemble(path, start):
    """[(address, instruction text)] of a code dump loaded at ``start``."""
    command = ["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", f"--adjust-vma={start:#x}", str(path)]
    return parse_listing(subprocess.run(command, capture_output=True, text=True, check=True).stdout)


def parse_listing(listing):
    """[(address, instruction text)] of objdump's listing (a long encoding's continuation lines dropped)."""
    rows = []
    for line in listing.splitlines():
        fields = line.split("\t")  # "address:", the bytes, the instruction; a long encoding's rest has no third
        if len(fields) >= 3 and re.fullmatch(r"\s*[0-9a-f]+:", fields[0]):
            rows.append((int(fields[0].strip()[:-1], 16), fields[2].strip()))
    return rows


def samples_by_address(data):
    """{address: samples} of the samples in compiled code, and the count of all samples."""
    script = subprocess.run(["perf", "script", "-i", str(data), "-F", "ip,dso"], capture_output=True, text=True)
    counts, total = collections.Counter(), 0
    for line in script.stdout.splitlines():
        fields = line.split()
        if len(fields) < 2:
            continue
        total += 1
        if "perf-" in fields[1] or "[unknown]" in fields[1]:
            counts[int(fields[0], 16)] += 1
    return counts, total


def apart_or_inside(first, last, other_first, other_last):
    """Whether loop [first, last] shares no code with the other, or is an inner loop well inside it."""
    apart = last < other_first or first > other_last
    inner = first >= other_first and last <= other_last and other_last - other_first > 3 * (last - first)
    return apart or inner


def hottest_loops(rows, counts, how_many):
    """The loops (a backward jump to an earlier address) with the most samples, most first; of loops that share
    code, one is kept only where it lies well inside the other (an inner loop, listed after its outer one):
    [(samples, first address, last address, instructions)]."""
    address_index = {a: i for i, (a, _) in enumerate(rows)}
    cumulative = [0]
    for a, _ in rows:
        cumulative.append(cumulative[-1] + counts.get(a, 0))
    loops = []
    for i, (a, text) in enumerate(rows):
        target = re.match(r"^j\w+\s+0x([0-9a-f]+)", text)
        if target and int(target.group(1), 16) < a and int(target.group(1), 16) in address_index:
            first = address_index[int(target.group(1), 16)]
            loops.append((cumulative[i + 1] - cumulative[first], first, i))
    loops.sort(key=lambda loop: (-loop[0], loop[2] - loop[1]))
    chosen = []
    for samples, first, last in loops:
        if all(apart_or_inside(first, last, f, l) for _, f, l in chosen):
            chosen.append((samples, first, last))
        if len(chosen) == how_many:
            break
    return [(s, rows[f][0], rows[l][0], rows[f : l + 1]) for s, f, l in chosen]


def describe(instructions):
    mix = collections.Counter(text.split()[0] for _, text in instructions)
    marks = {name: sum(1 for _, t in instructions if rx.match(t)) for name, rx in MARKERS.items()}
    index_work = sum(mix[op] for op in ("mov", "movslq", "lea", "sar", "add", "imul", "shl", "cltq", "movabs"))
    return mix, marks, index_work


def sample_study(work, seconds, warmup):
    """Start the weld study, sample it for ``seconds`` after ``warmup`` (its imports, the track's modes and the
    kernels' compile or load), read its compiled code out: (perf data path, {start: code dump}). Refuses where the
    study ended first, or perf or gdb could not reach it (ptrace not allowed, perf_event_paranoid)."""
    env = dict(os.environ, TI_SKIP_VERSION_CHECK="ON", PYTHONPATH=os.pathsep.join([str(HERE.parent), str(HERE)]))
    study = [sys.executable, str(HERE / "bench_weld_study.py"), "--no-contact-models", "--mgt", "400", "--threads", "1"]
    child = subprocess.Popen(study, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(warmup)
        if child.poll() is not None:
            raise SystemExit(f"the study ended (exit {child.returncode}) before the sampling began")
        data = work / "perf.data"
        record = ["perf", "record", "-e", "cpu-clock", "-F", "4000", "-p", str(child.pid), "-o", str(data)]
        done = subprocess.run([*record, "--", "sleep", str(seconds)], capture_output=True, text=True)
        if done.returncode != 0 or not data.exists():
            raise SystemExit(f"perf record could not sample the study: {done.stderr.strip()[-300:]}")
        codes = dump_code(child.pid, anonymous_executable_maps(child.pid), work)
        if not codes:
            raise SystemExit("gdb could not read the study's compiled code (is ptrace allowed?)")
    finally:
        child.kill()
        child.wait()
    return data, codes


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="how long to sample the running kernels")
    parser.add_argument(
        "--warmup", type=float, default=8.0, help="seconds before the sampling (longer with a cold kernel cache)"
    )
    parser.add_argument("--loops", type=int, default=8, help="hottest loops to print per kernel")
    parser.add_argument("--keep", default=None, help="folder to keep the annotated disassembly in")
    args = parser.parse_args()
    for tool in ("perf", "gdb", "objdump"):
        if shutil.which(tool) is None:
            raise SystemExit(f"{tool}: not found (this profile needs perf, gdb and objdump)")
    work = Path(tempfile.mkdtemp(prefix="machine_code_"))
    try:
        report(work, args)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def report(work, args):
    data, codes = sample_study(work, args.seconds, args.warmup)
    counts, total = samples_by_address(data)
    compiled = sum(counts.values())
    kernels = []
    for start, path in codes.items():
        rows = disassemble(path, start)
        samples = sum(counts.get(a, 0) for a, _ in rows)
        if samples >= 0.01 * max(compiled, 1):
            kernels.append((samples, start, rows))
    for samples, start, rows in sorted(kernels, reverse=True):
        share = 100 * samples / compiled
        print(f"compiled code at {start:#x} (a kernel, or several): {samples} samples, {share:.1f} % of all compiled")
        for loop_samples, first, last, instructions in hottest_loops(rows, counts, args.loops):
            mix, marks, index_work = describe(instructions)
            marked = ", ".join(f"{n} {name}" for name, n in marks.items() if n)
            common = ", ".join(f"{op} {n}" for op, n in mix.most_common(5))
            print(
                f"  {100 * loop_samples / samples:5.1f} %  loop {first:#x}-{last:#x}: {len(instructions)} "
                f"instructions, {index_work} of them integer moves and address arithmetic; {marked or 'no marker'}; "
                f"most common {common}"
            )
        if args.keep:
            keep = Path(args.keep)
            keep.mkdir(parents=True, exist_ok=True)
            lines = [f"{a:x} {counts.get(a, 0):6d}  {t}" for a, t in rows]
            (keep / f"code_{start:x}.txt").write_text("\n".join(lines) + "\n")
    print(f"kernels={len(kernels)} samples={total} compiled_share={compiled / max(total, 1):.3f}")


if __name__ == "__main__":
    main()
