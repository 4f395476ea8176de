"""Recovery of a bag whose recording never closed (crash, SIGKILL) or whose file was cut short.

An MCAP file is scanned record by record up to the first incomplete or corrupt one; the
schemas, channels and messages found before it are written into a new, indexed bag.  A
sqlite3 bag without metadata.yaml is copied the same way from its database.
"""

from __future__ import annotations

import mmap
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.interfaces import Connection, Qos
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
    #: Chunks whose content was corrupt (skipped whole; the records after them were kept).
    chunks_skipped: int = 0


class _Salvage:
    """Streams what a damaged MCAP holds into a new bag: channels as they appear, then their messages."""

    def __init__(self, writer: Writer) -> None:
        self.writer = writer
        self.schemas: dict[int, tuple[str, str]] = {}
        self.conns: dict[int, Connection] = {}
        self.messages = 0
        self.last_stamp_ns = 0
        #: File offset up to which every record was complete.
        self.good_end = 0
        self.chunks_skipped = 0
        self.bytes_corrupt = 0

    def schema(self, sid: int, name: str, text: str) -> None:
        self.schemas[sid] = (name, text)

    def channel(self, cid: int, sid: int, topic: str, meta: bytes) -> None:
        if cid in self.conns or sid not in self.schemas:
            return
        name, text = self.schemas[sid]
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(text, name))
        qos: list[Qos] = get_qos(meta)
        self.conns[cid] = self.writer.add_connection(topic, name, msgdef=text, rihs01=store.hash_rihs01(name),
                                                     offered_qos_profiles=qos)

    def message(self, cid: int, stamp_ns: int, payload: bytes) -> None:
        if cid in self.conns:
            # The indexed MCAP orders messages per chunk, so writing them in file order is enough.
            self.writer.write(self.conns[cid], stamp_ns, payload)
            self.messages += 1
            self.last_stamp_ns = max(self.last_stamp_ns, stamp_ns)


def _u16(b: Any, o: int) -> int:
    return int.from_bytes(b[o:o + 2], 'little')


def _u32(b: Any, o: int) -> int:
    return int.from_bytes(b[o:o + 4], 'little')


def _u64(b: Any, o: int) -> int:
    return int.from_bytes(b[o:o + 8], 'little')


def _string(b: Any, o: int, end: int) -> tuple[str, int]:
    n = _u32(b, o)
    if o + 4 + n > end:
        msg = 'string runs past its record'
        raise ValueError(msg)
    return bytes(b[o + 4:o + 4 + n]).decode(), o + 4 + n


def _records(data: Any, out: _Salvage, start: int, top: bool) -> None:
    """Parse the records of ``data`` (the file, or a decompressed chunk) from ``start``."""
    pos, size = start, len(data)
    while pos < size:
        if pos + 9 > size:
            msg = f'truncated record at byte {pos}'
            raise ValueError(msg)
        op, length = data[pos], _u64(data, pos + 1)
        body, end = pos + 9, pos + 9 + length
        if end > size:
            msg = f'truncated record at byte {pos}'
            raise ValueError(msg)
        if op == 0x03:
            name, o = _string(data, body + 2, end)
            _encoding, o = _string(data, o, end)
            text, _ = _string(data, o, end)
            out.schema(_u16(data, body), name, text)
        elif op == 0x04:
            topic, o = _string(data, body + 4, end)
            _encoding, o = _string(data, o, end)
            meta_len = _u32(data, o)
            out.channel(_u16(data, body), _u16(data, body + 2), topic, bytes(data[o + 4:o + 4 + meta_len]))
        elif op == 0x05:
            out.message(_u16(data, body), _u64(data, body + 6), bytes(data[body + 22:end]))
        elif op == 0x06 and top:
            uncompressed_size, crc = _u64(data, body + 16), _u32(data, body + 24)
            compression, o = _string(data, body + 28, end)
            compressed_size = _u64(data, o)
            try:
                raw = decompress(bytes(data[o + 8:o + 8 + compressed_size]), compression, uncompressed_size, crc)
                inner = _Salvage(out.writer)
                inner.schemas, inner.conns = dict(out.schemas), out.conns
                _records(raw, inner, 0, top=False)
            except Exception:  # noqa: BLE001 - any decoder's error means the same: this chunk is lost, go on
                out.chunks_skipped += 1
                out.bytes_corrupt += end - pos
            else:
                out.schemas.update(inner.schemas)
                out.messages += inner.messages
                out.last_stamp_ns = max(out.last_stamp_ns, inner.last_stamp_ns)
        elif op in (0x0F, 0x02) and top:  # data end / footer: everything before is data
            out.good_end = pos
            return
        pos = end
        if top:
            out.good_end = pos


def _salvage_mcap(storage: Path, dst: Path) -> Recovered:
    with storage.open('rb') as f:
        total = storage.stat().st_size
        if total < 8 or f.read(8) != _MAGIC:
            msg = f'{storage}: not an MCAP file (bad magic)'
            raise BagError(msg)
        writer = Writer(dst, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        out = _Salvage(writer)
        reason = ''
        try:
            with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as data:
                try:
                    _records(data, out, 8, top=True)
                except (ValueError, IndexError, UnicodeDecodeError, ReaderError) as err:
                    reason = str(err)
        except (WriterError, TypesysError) as err:
            writer.close()
            shutil.rmtree(dst, ignore_errors=True)
            msg = f'{storage}: recovery failed: {err}'
            raise BagError(msg) from None
        writer.close()
    if not out.conns:
        shutil.rmtree(dst, ignore_errors=True)
        msg = f'{storage}: nothing recoverable ({reason or "no channels"})'
        raise BagError(msg)
    return Recovered(dst, out.messages, total, total - out.good_end + out.bytes_corrupt, reason, out.last_stamp_ns,
                     out.chunks_skipped)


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
    return _salvage_mcap(storage, dst)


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
