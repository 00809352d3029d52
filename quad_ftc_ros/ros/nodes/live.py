"""The live view: the recorder's topics served while it records them, on a Foxglove WebSocket
server at 127.0.0.1 (foxglove-sdk), each as the ROS 2 message it is: CDR bytes as they came
over DDS, with the full message definition as a ``ros2msg`` schema. The Foxglove app (Open
connection, ``ws://localhost:PORT``) and msg_configs/foxglove_layout.json show the run as it
flies; nothing is sent to a client that has not subscribed to a channel.
"""

from __future__ import annotations

import socket
from typing import Callable

from quad_ftc_ros.core.errors import ConfigError, QuadFtcError

HOST = '127.0.0.1'       # the view never leaves this machine
DEFAULT_PORT = 8765      # Foxglove's own default


def check_port(port: int) -> None:
    """QuadFtcError unless a server could listen on HOST:``port`` now (the run's start, before
    any node, says so in one line)."""
    if not 0 < port < 65536:
        raise QuadFtcError(f'--live {port}: a port is 1..65535')
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((HOST, port))
        except OSError as exc:
            raise QuadFtcError(f'--live {port}: {HOST}:{port} cannot be served '
                               f'({exc.strerror}); pick another port') from None


class LiveView:
    """One server of channels: ``channel(topic, type, definition)`` gives the function that
    serves one message of that topic, ``log(cdr_bytes, log_time=ns)``; ``start()`` then opens
    the server, so that a client that connects sees every channel already there (subscribing
    to a channel the server is still adding is refused)."""

    def __init__(self, port: int, name: str, source: str) -> None:
        import foxglove  # only a run with --live loads it

        self._foxglove = foxglove
        self.port, self.name, self.source = port, name, source
        self.context = foxglove.Context()
        self.channels = []
        self.server = None

    @property
    def url(self) -> str:
        return f'ws://{HOST}:{self.port}'

    def channel(self, topic: str, msgtype: str, definition: str) -> Callable[..., None]:
        foxglove = self._foxglove
        schema = foxglove.Schema(name=msgtype, encoding='ros2msg', data=definition.encode())
        channel = foxglove.Channel(topic, schema=schema, message_encoding='cdr',
                                   context=self.context)
        self.channels.append(channel)
        return channel.log

    def start(self) -> None:
        try:
            self.server = self._foxglove.start_server(name=self.name, host=HOST,
                                                      port=self.port, context=self.context)
        except RuntimeError as exc:      # the port is taken, most often
            raise ConfigError(self.source, 'live_port', f'{self.port}: cannot serve on '
                              f'{HOST}: {exc}') from None

    def close(self) -> None:
        for channel in self.channels:
            channel.close()
        if self.server is not None:
            self.server.stop()
