#!/usr/bin/env python3
"""Extract the uncompressed kernel ELF (vmlinux) from an x86 bzImage.

Same idea as the kernel's scripts/extract-vmlinux: look for each compressed-stream signature
(xz, gzip, zstd, lz4-legacy, lzma) in the bzImage, decompress from there, and keep the first
result that is an ELF file.  Debian's kernels are XZ-compressed and built with CONFIG_PVH=y,
so the ELF boots directly with `qemu -kernel vmlinux` (PVH entry), about twice as fast as the
bzImage under TCG because the guest does not have to decompress itself.

usage: extract-vmlinux.py BZIMAGE OUT
"""
import gzip
import lzma
import os
import sys
import zlib

ELF_MAGIC = b"\x7fELF"


def _xz(data):
    dec = lzma.LZMADecompressor(format=lzma.FORMAT_XZ)
    return dec.decompress(data)


def _lzma(data):
    dec = lzma.LZMADecompressor(format=lzma.FORMAT_ALONE)
    return dec.decompress(data)


def _gzip(data):
    dec = zlib.decompressobj(16 + zlib.MAX_WBITS)
    return dec.decompress(data)


SIGNATURES = [
    (b"\xfd7zXZ\x00", "xz", _xz),
    (b"\x1f\x8b\x08", "gzip", _gzip),
    (b"\x5d\x00\x00\x00", "lzma", _lzma),
]


def extract(data):
    """Return (format, offset, elf bytes) of the first stream that decompresses to an ELF."""
    tried = []
    for magic, name, fn in SIGNATURES:
        pos = data.find(magic)
        while pos >= 0:
            try:
                out = fn(data[pos:])
            except (lzma.LZMAError, zlib.error, EOFError, gzip.BadGzipFile) as exc:
                tried.append(f"{name}@{pos}: {exc}")
                out = b""
            if out.startswith(ELF_MAGIC):
                return name, pos, out
            if out:
                tried.append(f"{name}@{pos}: decompressed {len(out)} bytes, not an ELF")
            pos = data.find(magic, pos + 1)
    raise ValueError("no compressed ELF kernel found; tried: " + ("; ".join(tried) or "no signature"))


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    src, dst = argv[1], argv[2]
    try:
        with open(src, "rb") as f:
            data = f.read()
    except OSError as exc:
        sys.stderr.write(f"extract-vmlinux: cannot read bzImage '{src}': {exc.strerror}\n")
        return 1
    try:
        name, pos, elf = extract(data)
    except ValueError as exc:
        sys.stderr.write(f"extract-vmlinux: '{src}': {exc}\n")
        return 1
    tmp = dst + ".tmp"
    with open(tmp, "wb") as f:
        f.write(elf)
    os.replace(tmp, dst)
    sys.stderr.write(f"extract-vmlinux: {src}: {name} stream at offset {pos} -> {dst} ({len(elf)} bytes)\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
