"""What the live view costs the loop: `quad-ftc run paper_fig4_dsf` plain, with `--live` and no
client, and with `--live` and one client subscribed to every channel (it reads and drops what
it gets), in separate processes and composed; the loop's wall time from the plant's log,
median of ROUNDS interleaved rounds, measured in one run on this machine.

Run: python benchmarks/bench_live.py   (prints figures; asserts nothing)
"""

from __future__ import annotations

import asyncio
import json
from pathlib import Path
import re
import socket
import statistics
import subprocess
import sys
import tempfile
import threading

from tornado.httpclient import HTTPRequest
from tornado.websocket import websocket_connect

from quad_ftc_ros.core.scenario import load_scenario

ROUNDS = 3
SCENARIO = 'paper_fig4_dsf'
VARIANTS = ('plain', 'live', 'live + client')


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def client(port: int, counted: list[int], stop: threading.Event) -> None:
    """Subscribe to every channel the server advertises; count the messages until closed."""
    async def run() -> None:
        while not stop.is_set():
            try:
                connection = await websocket_connect(HTTPRequest(f'ws://127.0.0.1:{port}'),
                                                     subprotocols=['foxglove.sdk.v1'])
                break
            except OSError:
                await asyncio.sleep(0.05)
        else:
            return
        while (frame := await connection.read_message()) is not None:
            if isinstance(frame, str):
                message = json.loads(frame)
                if message['op'] == 'advertise':
                    connection.write_message(json.dumps({'op': 'subscribe', 'subscriptions': [
                        {'id': c['id'], 'channelId': c['id']} for c in message['channels']]}))
            else:
                counted[0] += 1
    asyncio.run(run())


def loop_wall(variant: str, composed: bool) -> tuple[float, int]:
    """Wall seconds of the loop of one run, and the messages the client received."""
    port, counted, stop = free_port(), [0], threading.Event()
    live = [] if variant == 'plain' else ['--live', str(port)]
    watcher = (threading.Thread(target=client, args=(port, counted, stop), daemon=True)
               if variant == 'live + client' else None)
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bag'
        if watcher is not None:
            watcher.start()
        done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', SCENARIO,
                               '--bag', str(bag), *live, *(['--composed'] if composed else [])],
                              capture_output=True, text=True, timeout=600)
        stop.set()
        if watcher is not None:
            watcher.join(timeout=30)
        if done.returncode != 0:
            raise SystemExit(f'run failed: {done.stderr.strip()[-500:]}')
        log = (bag / 'run' / ('composed.log' if composed else 'plant.log')).read_text()
        return float(re.search(r'simulated in ([\d.]+) s wall', log).group(1)), counted[0]


def main() -> None:
    steps = load_scenario(SCENARIO).steps
    print(f'{SCENARIO}: quad-ftc run, {steps} steps, median of {ROUNDS} interleaved rounds')
    for composed in (False, True):
        walls = {name: [] for name in VARIANTS}
        received = 0
        for _ in range(ROUNDS):
            for name in VARIANTS:
                wall, count = loop_wall(name, composed)
                walls[name].append(wall)
                received = max(received, count)
        per_step = {name: statistics.median(w) / steps * 1e6 for name, w in walls.items()}
        mode = 'composed' if composed else 'separate'
        for name in VARIANTS:
            print(f'  {mode:<9} {name:<14} {per_step[name]:>8.1f} us/step '
                  f'({per_step[name] / per_step["plain"]:.2f}x plain)')
        print(f'  {mode:<9} the client received up to {received} messages in a run')


if __name__ == '__main__':
    main()
