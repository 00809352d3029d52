"""Rebuild a bag whose recorder died before closing it (no metadata.yaml, no MCAP summary).

The recorder closes an MCAP chunk and flushes the file every ``FLUSH_PERIOD`` seconds, so what
a SIGKILL loses is at most that much of the end of the run. Recovery reads every complete
record of the truncated file with the ``mcap`` stream reader, writes a proper rosbag2 bag in
its place (the damaged file is kept as ``<name>.mcap.partial``) and marks it incomplete. The
folder's one .mcap is recovered whatever its name, so a bag folder copied off a full disk
under another name recovers too.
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


MCAP_MAGIC = b'\x89MCAP0\r\n'   # an MCAP file begins and, once closed, ends with it


def needs_recovery(folder: Path) -> bool:
    """True for a bag folder (or its .mcap) whose recording was not closed: an .mcap but no
    metadata.yaml, or an .mcap cut short (a metadata.yaml beside it or not)."""
    return unclosed_reason(folder) is not None


def unclosed_reason(folder: Path) -> str | None:
    """Why a bag folder (or its .mcap) needs recovery, in words; None when it does not."""
    folder = _folder(Path(folder))
    found = sorted(folder.glob('*.mcap'))
    if not found:
        return None
    if not (folder / 'metadata.yaml').is_file():
        return 'no metadata.yaml'
    cut = [path.name for path in found if _cut_short(path)]
    return f'{cut[0]} is cut short (no MCAP footer)' if cut else None


def _cut_short(path: Path) -> bool:
    """An MCAP file (it begins with the magic) that does not end with the magic its writer
    closes it with; what does not begin with it is no MCAP file, and not ours to rebuild."""
    try:
        with open(path, 'rb') as stream:
            if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                return False
            stream.seek(0, 2)
            if stream.tell() < 2 * len(MCAP_MAGIC):
                return True
            stream.seek(-len(MCAP_MAGIC), 2)
            return stream.read() != MCAP_MAGIC
    except OSError:
        return False         # unreadable: the reader says so, recovery would not help


def _folder(path: Path) -> Path:
    return path.parent if path.suffix == '.mcap' else path


def mcap_to_recover(path: Path) -> Path:
    """The one .mcap of a bag folder, whatever its name (a copied or renamed folder keeps the
    old one), or the .mcap given; BagError saying what to do otherwise."""
    path = Path(path)
    if path.suffix == '.mcap':
        if not path.is_file():
            raise BagError(f'{path}: no such file')
        return path
    found = sorted(path.glob('*.mcap'))
    if not found:
        raise BagError(f'{path}: no .mcap file in it to recover')
    if len(found) > 1:
        raise BagError(f'{path}: holds {len(found)} .mcap files ('
                       + ', '.join(p.name for p in found) + '); name the one to recover: '
                       f'quad-ftc recover {found[0]}')
    return found[0]


def recovery_advice(folder: Path) -> str:
    """What to do with a bag folder the recorder did not close: the recover command where it
    will work, else why it will not."""
    try:
        source = mcap_to_recover(folder)
    except BagError as exc:
        return str(exc)
    if not any(isinstance(record, Channel) for record in _complete_records(source)):
        return (f'{source.name} holds no complete chunk (the recorder died before its first '
                'flush): there is nothing to recover')
    return f'`quad-ftc recover {folder}` rebuilds what was written'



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
        # The rebuilt file is named after the folder, as its metadata.yaml says.
        source.rename(folder / f'{source.name}.partial')
        shutil.move(str(rebuilt / f'{folder.name}.mcap'), str(folder / f'{folder.name}.mcap'))
        shutil.move(str(rebuilt / 'metadata.yaml'), str(folder / 'metadata.yaml'))


def recover_bag(path: Path) -> dict[str, int]:
    """Rebuild a bag folder (or the folder of the .mcap given) from its truncated .mcap;
    return the messages recovered per topic."""
    source = mcap_to_recover(Path(path))
    folder = source.parent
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
