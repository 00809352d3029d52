"""Rebuild a bag whose recorder died before closing it (no metadata.yaml, no MCAP summary).

The recorder closes an MCAP chunk and flushes the file every ``FLUSH_PERIOD`` seconds, so what
a SIGKILL loses is at most that much of the end of the run. Recovery reads every complete
record of the truncated file with the ``mcap`` stream reader, writes a proper rosbag2 bag in
its place (the damaged file is kept as ``<name>.mcap.partial``) and marks it incomplete.
"""

from __future__ import annotations

import json
from pathlib import Path
import shutil
import struct
import tempfile

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.bags.reader import BagError

SIDECAR = 'quad_ftc_ros.json'   # the recorder's metadata, written when it starts


def needs_recovery(folder: Path) -> bool:
    """True for a bag folder with an .mcap but no metadata.yaml."""
    folder = Path(folder)
    return not (folder / 'metadata.yaml').is_file() and any(folder.glob('*.mcap'))


def _complete_records(path: Path):
    """Every record of an MCAP file up to where it was cut off."""
    with open(path, 'rb') as stream:
        reader = StreamReader(stream, validate_crcs=True)
        try:
            yield from reader.records
        except (McapError, EOFError, ValueError, struct.error):
            return


def _rebuild(folder: Path, source: Path, schemas, channels, messages, metadata,
             counts: dict[str, int]) -> None:
    """Write the complete records into a new bag beside ``folder``, then swap it in."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with tempfile.TemporaryDirectory(dir=folder.parent) as tmp:
        rebuilt = Path(tmp) / folder.name
        writer = Writer(rebuilt, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        connections = {}
        for channel_id, channel in channels.items():
            msgtype = schemas[channel.schema_id].name
            connections[channel_id] = writer.add_connection(channel.topic, msgtype,
                                                            typestore=typestore)
        for message in messages:
            writer.write(connections[message.channel_id], message.log_time, message.data)
            counts[channels[message.channel_id].topic] += 1
        for key, value in metadata.items():
            writer.set_custom_data(f'quad_ftc_ros.{key}', json.dumps(value, sort_keys=True))
        writer.set_custom_data('quad_ftc_ros.complete', 'false')
        writer.set_custom_data('quad_ftc_ros.recovered', json.dumps(counts, sort_keys=True))
        writer.close()
        source.rename(folder / f'{source.name}.partial')
        shutil.move(str(rebuilt / source.name), str(source))
        shutil.move(str(rebuilt / 'metadata.yaml'), str(folder / 'metadata.yaml'))


def recover_bag(folder: Path) -> dict[str, int]:
    """Rebuild ``folder`` from its truncated .mcap; return the messages recovered per topic."""
    folder = Path(folder)
    source = folder / f'{folder.name}.mcap'
    if not source.is_file():
        raise BagError(f'{folder}: no {source.name} to recover')
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    for record in _complete_records(source):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            messages.append(record)
    if not channels:
        raise BagError(f'{folder}: nothing recoverable in {source.name} (no complete chunk)')
    sidecar = folder / SIDECAR
    metadata = json.loads(sidecar.read_text()) if sidecar.is_file() else {}
    counts = {channel.topic: 0 for channel in channels.values()}
    try:
        _rebuild(folder, source, schemas, channels, messages, metadata, counts)
    except OSError as exc:     # a full disk: the rebuilt copy needs as much room as the bag
        raise BagError(f'{folder}: cannot rebuild it here ({exc.strerror}; it needs about '
                       f'{source.stat().st_size / 1e6:.1f} MB free beside it); the partial '
                       f'{source.name} is untouched: free space, then quad-ftc recover '
                       f'{folder}') from None
    return counts
