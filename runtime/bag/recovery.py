"""Recovery of a bag whose recording never closed (crash, SIGKILL) or whose file was cut short.

An MCAP file is scanned record by record up to the first incomplete or corrupt one; the
schemas, channels and messages found before it are written into a new, indexed bag.  A
sqlite3 bag without metadata.yaml is copied the same way from its database.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

from rosbags.interfaces import Qos
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.rosbag2.storage_mcap import decompress, get_qos
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

from runtime.bag.errors import BagError

_MAGIC = b'\x89MCAP0\r\n'


@dataclass(frozen=True)
class Recovered:
    """What :func:`recover` salvaged: the new bag and how much of the old one was lost."""

    path: Path
    messages: int
    bytes_total: int
    #: Bytes of the damaged file that could not be used (the unfinished tail).
    bytes_skipped: int
    #: Why the scan stopped (e.g. 'truncated record at byte 123456'), '' when the file ended cleanly.
    reason: str
    #: Capture time of the last message salvaged (ns), 0 when nothing was.
    last_stamp_ns: int


@dataclass
class _Scan:
    schemas: dict[int, tuple[str, str, str]]
    channels: dict[int, tuple[int, str, bytes]]
    messages: list[tuple[int, int, bytes]]
    good_end: int
    reason: str


def _u16(b: bytes, o: int) -> int:
    return int.from_bytes(b[o:o + 2], 'little')


def _u32(b: bytes, o: int) -> int:
    return int.from_bytes(b[o:o + 4], 'little')


def _u64(b: bytes, o: int) -> int:
    return int.from_bytes(b[o:o + 8], 'little')


def _string(b: bytes, o: int) -> tuple[str, int]:
    n = _u32(b, o)
    if o + 4 + n > len(b):
        msg = 'string runs past its record'
        raise ValueError(msg)
    return b[o + 4:o + 4 + n].decode(), o + 4 + n


def _records(data: bytes, scan: _Scan, base: int | None) -> None:
    """Parse the records in ``data``; ``base`` is their file offset (None inside a chunk)."""
    pos = 0
    while pos < len(data):
        if pos + 9 > len(data):
            msg = f'truncated record at byte {pos + (base or 0)}'
            raise ValueError(msg)
        op, size = data[pos], _u64(data, pos + 1)
        body_start = pos + 9
        if body_start + size > len(data):
            msg = f'truncated record at byte {pos + (base or 0)}'
            raise ValueError(msg)
        body = data[body_start:body_start + size]
        if op == 0x03:
            sid = _u16(body, 0)
            name, o = _string(body, 2)
            enc, o = _string(body, o)
            text, _ = _string(body, o)
            scan.schemas[sid] = (name, enc, text)
        elif op == 0x04:
            cid, sid = _u16(body, 0), _u16(body, 2)
            topic, o = _string(body, 4)
            _enc, o = _string(body, o)
            meta_len = _u32(body, o)
            scan.channels[cid] = (sid, topic, body[o + 4:o + 4 + meta_len])
        elif op == 0x05:
            scan.messages.append((_u16(body, 0), _u64(body, 6), body[22:]))
        elif op == 0x06 and base is not None:
            uncompressed_size, crc = _u64(body, 16), _u32(body, 24)
            compression, o = _string(body, 28)
            compressed_size = _u64(body, o)
            raw = decompress(body[o + 8:o + 8 + compressed_size], compression, uncompressed_size, crc)
            inner = _Scan(dict(scan.schemas), dict(scan.channels), [], 0, '')
            _records(raw, inner, None)
            scan.schemas, scan.channels = inner.schemas, inner.channels
            scan.messages.extend(inner.messages)
        elif op in (0x0F, 0x02) and base is not None:  # data end / footer: everything before is data
            scan.good_end = base + pos
            return
        pos = body_start + size
        if base is not None:
            scan.good_end = base + pos


def _scan_mcap(path: Path) -> tuple[_Scan, int]:
    data = path.read_bytes()
    scan = _Scan({}, {}, [], 0, '')
    if data[:8] != _MAGIC:
        msg = f'{path}: not an MCAP file (bad magic)'
        raise BagError(msg)
    try:
        _records(data[8:], scan, 8)
    except (ValueError, IndexError, UnicodeDecodeError, ReaderError) as err:
        scan.reason = str(err)
    return scan, len(data)


def _write(out: Path, scan: _Scan) -> int:
    writer = Writer(out, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = {}
    try:
        for cid, (sid, topic, meta) in sorted(scan.channels.items()):
            if sid not in scan.schemas:
                continue
            name, _encoding, text = scan.schemas[sid]
            store = get_typestore(Stores.EMPTY)
            store.register(get_types_from_msg(text, name))
            qos: list[Qos] = get_qos(meta)
            conns[cid] = writer.add_connection(topic, name, msgdef=text, rihs01=store.hash_rihs01(name),
                                               offered_qos_profiles=qos)
        written = 0
        for cid, stamp_ns, payload in sorted(scan.messages, key=lambda x: x[1]):
            if cid in conns:
                writer.write(conns[cid], stamp_ns, payload)
                written += 1
    finally:
        writer.close()
    return written


def recover(path: str | Path, out: str | Path | None = None) -> Recovered:
    """Salvage an unclosed or truncated bag at ``path`` into a new bag ``out`` (default: ``<path>-recovered``)."""
    src = Path(path)
    dst = Path(out) if out is not None else src.with_name(src.name + '-recovered')
    if dst.exists():
        msg = f'{dst}: exists already, not overwriting with the recovered bag'
        raise BagError(msg)
    files = [src] if src.is_file() else sorted([*src.glob('*.mcap'), *src.glob('*.db3')])
    if not files:
        msg = f'{src}: no .mcap or .db3 file to recover'
        raise BagError(msg)
    storage = files[0]
    if storage.suffix == '.db3':
        return _recover_sqlite(storage, dst)
    scan, total = _scan_mcap(storage)
    if not scan.channels:
        msg = f'{storage}: nothing recoverable ({scan.reason or "no channels"})'
        raise BagError(msg)
    try:
        written = _write(dst, scan)
    except (WriterError, TypesysError) as err:
        shutil.rmtree(dst, ignore_errors=True)
        msg = f'{storage}: recovery failed: {err}'
        raise BagError(msg) from None
    last = max((s for _, s, _ in scan.messages), default=0)
    return Recovered(dst, written, total, total - scan.good_end, scan.reason, last)


def _recover_sqlite(storage: Path, dst: Path) -> Recovered:
    try:
        with Reader(storage) as reader:
            writer = Writer(dst, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
            writer.open()
            try:
                conns = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest,
                                                     offered_qos_profiles=c.ext.offered_qos_profiles)  # type: ignore[union-attr]
                         for c in reader.connections}
                written, last = 0, 0
                for conn, stamp_ns, payload in reader.messages():
                    writer.write(conns[conn.id], stamp_ns, payload)
                    written, last = written + 1, max(last, stamp_ns)
            finally:
                writer.close()
    except (ReaderError, WriterError) as err:
        msg = f'{storage}: recovery failed: {err}'
        raise BagError(msg) from None
    size = storage.stat().st_size
    return Recovered(dst, written, size, 0, '', last)
