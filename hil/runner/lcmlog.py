"""The LCM log file format (what lcm-logger writes), read and written without the LCM library.

Each event: sync word 0xEDA1DA01, event number (int64), timestamp [µs] (int64), channel length
(int32), data length (int32), channel (ASCII), data; all big-endian.  The reader is incremental
(LogTail) so that the runner can follow a log while a process writes it.
"""
from __future__ import annotations

import struct
from typing import Iterator, NamedTuple

SYNC = 0xEDA1DA01
_HDR = struct.Struct(">IqqII")


class Event(NamedTuple):
    number: int
    utime: int
    channel: str
    data: bytes


class LogError(ValueError):
    pass


def encode_event(ev: Event) -> bytes:
    ch = ev.channel.encode("ascii")
    return _HDR.pack(SYNC, ev.number, ev.utime, len(ch), len(ev.data)) + ch + ev.data


def parse(buf: bytes, path: str = "<log>", offset: int = 0) -> tuple[list[Event], int]:
    """Events in buf[offset:], and the offset of the first incomplete event (or len(buf))."""
    out = []
    n = len(buf)
    while offset + _HDR.size <= n:
        sync, num, ut, clen, dlen = _HDR.unpack_from(buf, offset)
        if sync != SYNC:
            raise LogError(f"{path}: byte {offset}: bad sync word 0x{sync:08X} (expected 0x{SYNC:08X}): "
                           "not an LCM log or corrupt")
        if clen > 256 or dlen > 64 * 1024 * 1024:
            raise LogError(f"{path}: byte {offset}: implausible event sizes (channel {clen}, data {dlen})")
        end = offset + _HDR.size + clen + dlen
        if end > n:
            break
        ch = buf[offset + _HDR.size: offset + _HDR.size + clen].decode("ascii", errors="replace")
        out.append(Event(num, ut, ch, bytes(buf[offset + _HDR.size + clen: end])))
        offset = end
    if n - offset >= 4 and struct.unpack_from(">I", buf, offset)[0] != SYNC:
        raise LogError(f"{path}: byte {offset}: bad sync word (expected 0x{SYNC:08X}): not an LCM log or corrupt")
    return out, offset


def read(path: str, truncated_ok: bool = False) -> list[Event]:
    """Every event of a log.  A last event cut short (a writer killed mid-write) is an error,
    or with truncated_ok dropped (read_truncated tells how many bytes were left over)."""
    with open(path, "rb") as fh:
        buf = fh.read()
    evs, off = parse(buf, path)
    if off != len(buf) and not truncated_ok:
        raise LogError(f"{path}: truncated last event at byte {off} of {len(buf)}")
    read.leftover = len(buf) - off  # type: ignore[attr-defined]
    return evs


class LogTail:
    """Follows a growing log file: each poll() returns the events completed since the last."""

    def __init__(self, path: str):
        self.path = path
        self.offset = 0
        self.pending = b""

    def poll(self) -> list[Event]:
        try:
            with open(self.path, "rb") as fh:
                fh.seek(self.offset)
                new = fh.read()
        except FileNotFoundError:
            return []
        self.offset += len(new)
        buf = self.pending + new
        evs, off = parse(buf, self.path)
        self.pending = buf[off:]
        return evs


class Writer:
    def __init__(self, path: str):
        self.fh = open(path, "wb")
        self.n = 0

    def write(self, channel: str, data: bytes, utime: int) -> None:
        self.fh.write(encode_event(Event(self.n, utime, channel, data)))
        self.n += 1

    def flush(self) -> None:
        self.fh.flush()

    def close(self) -> None:
        self.fh.close()


def iter_channel(events: list[Event], channel: str) -> Iterator[Event]:
    return (e for e in events if e.channel == channel)
