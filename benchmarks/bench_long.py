"""A long run through the graph: memory stays flat and time grows linearly.

`quad-ftc run` of the Fig. 4 task with DSF stretched to DURATION simulated seconds
(`--composed`, `--compression zstd`, no markers), sampling the resident memory (VmRSS) of
every process of the run (the entry script, the composed node process) every SAMPLE s, and
the bag's size as a clock of progress. Prints RSS per process at the end of the first
simulated minute and at the end, the growth after the first minute (target < 10 MB), and the
bag's growth rate (MB/s, zstd) in each quarter of the loop: linear time means equal rates.

Run: python benchmarks/bench_long.py [DURATION]   (default 3600 s; prints figures; asserts
nothing; needs ~2 GB free in /tmp for a 1 h bag)
"""

from __future__ import annotations

from pathlib import Path
import re
import subprocess
import sys
import tempfile
import time

import psutil
import yaml

from quad_ftc_ros.core.scenario import load_scenario

SAMPLE = 1.0          # [s] between samples


def run_rss(process: psutil.Process) -> dict[int, tuple[str, float]]:
    """pid -> (what it is, resident memory [MB]) of the run's processes."""
    found = {}
    for member in [process, *process.children(recursive=True)]:
        try:
            command = member.cmdline()
            rss = member.memory_info().rss / 2**20
        except psutil.Error:
            continue
        found[member.pid] = ('entry script' if member.pid == process.pid
                             else ' '.join(command[1:4]), rss)
    return found


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 3600.0
    source = yaml.safe_load(Path(load_scenario('paper_fig4_dsf').source).read_text())
    with tempfile.TemporaryDirectory() as tmp:
        scenario = Path(tmp) / 'long.yaml'
        scenario.write_text(yaml.safe_dump({**source, 'name': 'long', 'duration': duration}))
        bag = Path(tmp) / 'bag'
        started = time.monotonic()
        run = subprocess.Popen([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', str(scenario),
                                '--bag', str(bag), '--composed', '--compression', 'zstd',
                                '--markers-every', '0'], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
        samples: list[tuple[float, dict[int, float]]] = []
        sizes: list[tuple[float, float]] = []
        names: dict[int, str] = {}
        process = psutil.Process(run.pid)
        # While the loop runs: once the bag is closed the entry script reads it for its summary.
        while run.poll() is None and not (bag / 'metadata.yaml').exists():
            now = time.monotonic() - started
            members = run_rss(process)
            names.update({pid: name for pid, (name, _) in members.items()})
            samples.append((now, {pid: rss for pid, (_, rss) in members.items()}))
            mcap = next(bag.glob('*.mcap'), None) if bag.is_dir() else None
            if mcap is not None:
                sizes.append((now, mcap.stat().st_size / 1e6))
            time.sleep(SAMPLE)
        output, _ = run.communicate()
        if run.returncode != 0:
            raise SystemExit(f'run failed ({run.returncode}): {output[-800:]}')
        log = (bag / 'run' / 'composed.log').read_text()
    loop = float(re.search(r'simulated in ([\d.]+) s wall', log).group(1))
    total = time.monotonic() - started
    print(f'{duration:g} s simulated: loop {loop:.1f} s wall (real-time factor '
          f'{duration / loop:.1f}), whole run {total:.1f} s')
    first_minute = samples[0][0] + (samples[-1][0] - samples[0][0]) * 60.0 / duration
    baseline = next(s for s in samples if s[0] >= first_minute)
    last = [s for s in samples if s[1]][-1]
    print(f'{"process":<44} {"RSS after 1 min [MB]":>21} {"at the end [MB]":>16} '
          f'{"growth [MB]":>12}')
    for pid, name in names.items():
        if pid in baseline[1] and pid in last[1]:
            peak = max(s[1].get(pid, 0.0) for s in samples if s[0] >= baseline[0])
            print(f'{name[:44]:<44} {baseline[1][pid]:>21.1f} {last[1][pid]:>16.1f} '
                  f'{peak - baseline[1][pid]:>+12.1f}')
    print('target: growth < 10 MB per process after the first minute')
    growing = [(t, size) for t, size in sizes if size > 0.0]
    if len(growing) > 8:
        t0, t1 = growing[0][0], growing[-1][0]
        edges = [t0 + (t1 - t0) * q / 4 for q in range(5)]
        rates = []
        for a, b in zip(edges, edges[1:]):
            inside = [(t, size) for t, size in growing if a <= t <= b]
            if len(inside) > 1:
                rates.append((inside[-1][1] - inside[0][1]) / (inside[-1][0] - inside[0][0]))
        print('bag growth per quarter of the loop [MB/s]: '
              + ', '.join(f'{rate:.2f}' for rate in rates)
              + f' (last / first {rates[-1] / rates[0]:.2f}; linear time: 1)')


if __name__ == '__main__':
    main()
