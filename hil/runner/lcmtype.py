"""Bulk decoding of LCM messages of a fixed-size struct type, read from its .lcm file.

lcm-gen's Python classes decode one message at a time (tens of µs each); a session has a
message per tick per channel, so the runner decodes a whole channel at once: a struct whose
members are primitives or constant-size arrays is, on the wire, the 8-byte fingerprint followed
by its members in order, big-endian: a numpy structured dtype.  The fingerprint is computed with
lcm-gen's algorithm (lcmgen.c: lcm_struct_hash) and checked on every message, so a log written
by another version of the type is refused, not misread.
"""
from __future__ import annotations

import re

import numpy as np

_PRIM = {"int8_t": ">i1", "int16_t": ">i2", "int32_t": ">i4", "int64_t": ">i8", "float": ">f4",
         "double": ">f8", "boolean": ">i1", "byte": ">u1"}
M64 = (1 << 64) - 1


class LcmTypeError(ValueError):
    pass


def _hash_update(v: int, c: int) -> int:
    """lcm-gen's hash step on an int64: v = ((v << 8) ^ (v >> 55)) + c, >> arithmetic."""
    if c >= 128:
        c -= 256  # (signed) char
    sv = v - (1 << 64) if v >> 63 else v
    return ((((v << 8) & M64) ^ ((sv >> 55) & M64)) + c) & M64


def _hash_string(v: int, s: str) -> int:
    v = _hash_update(v, len(s))
    for ch in s.encode("ascii"):
        v = _hash_update(v, ch)
    return v


class LcmStruct:
    def __init__(self, path: str):
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        text = re.sub(r"//[^\n]*", "", text)
        text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
        m = re.search(r"package\s+(\w+)\s*;", text)
        self.package = m.group(1) if m else ""
        m = re.search(r"struct\s+(\w+)\s*\{(.*?)\}", text, flags=re.S)
        if not m:
            raise LcmTypeError(f"{path}: no struct definition")
        self.name = m.group(1)
        self.members: list[tuple[str, str, list[str]]] = []
        for decl in m.group(2).split(";"):
            decl = decl.strip()
            if not decl or decl.startswith("const "):
                if decl.startswith("const "):
                    raise LcmTypeError(f"{path}: constants are not supported by the bulk decoder")
                continue
            dm = re.fullmatch(r"(\w+)\s+(\w+)((?:\s*\[\s*\w+\s*\])*)", decl)
            if not dm:
                raise LcmTypeError(f"{path}: cannot read member declaration {decl!r}")
            typ, name, dims = dm.group(1), dm.group(2), re.findall(r"\[\s*(\w+)\s*\]", dm.group(3))
            if typ not in _PRIM:
                raise LcmTypeError(f"{path}: member {name}: type {typ} is not a fixed-size primitive")
            if any(not d.isdigit() for d in dims):
                raise LcmTypeError(f"{path}: member {name}: variable-size arrays are not supported")
            self.members.append((typ, name, dims))
        v = 0x12345678
        for typ, name, dims in self.members:
            v = _hash_string(v, name)
            v = _hash_string(v, typ)
            v = _hash_update(v, len(dims))
            for d in dims:
                v = _hash_update(v, 0)  # LCM_CONST
                v = _hash_string(v, d)
        self.hash = v
        self.fingerprint = (((v << 1) & M64) + (v >> 63)) & M64
        fields = [("_fingerprint", ">u8")]
        for typ, name, dims in self.members:
            shape = tuple(int(d) for d in dims)
            fields.append((name, _PRIM[typ], shape) if shape else (name, _PRIM[typ]))
        self.dtype = np.dtype(fields)

    def decode(self, payloads: list[bytes], channel: str = "") -> np.ndarray:
        """All messages at once -> structured array (one row per message)."""
        if not payloads:
            return np.zeros(0, dtype=self.dtype)
        bad = [i for i, p in enumerate(payloads) if len(p) != self.dtype.itemsize]
        if bad:
            raise LcmTypeError(f"{channel}: message {bad[0]} is {len(payloads[bad[0]])} bytes, "
                               f"{self.package}.{self.name} is {self.dtype.itemsize}")
        arr = np.frombuffer(b"".join(payloads), dtype=self.dtype)
        wrong = np.flatnonzero(arr["_fingerprint"] != self.fingerprint)
        if wrong.size:
            raise LcmTypeError(f"{channel}: message {int(wrong[0])} has fingerprint "
                               f"0x{int(arr['_fingerprint'][wrong[0]]):016x}, expected "
                               f"0x{self.fingerprint:016x} ({self.package}.{self.name}): another version of the type")
        return arr

    def encode(self, rows: np.ndarray) -> list[bytes]:
        """Inverse of decode (tests, tools)."""
        rows = np.asarray(rows, dtype=self.dtype).copy()
        rows["_fingerprint"] = self.fingerprint
        b = rows.tobytes()
        n = self.dtype.itemsize
        return [b[i:i + n] for i in range(0, len(b), n)]
