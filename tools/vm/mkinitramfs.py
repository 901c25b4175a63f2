#!/usr/bin/env python3
"""Build the vcan guest's initramfs: busybox-static, the kernel modules the guest needs
(virtio PCI/MMIO, 9p over virtio, overlayfs, CAN, CAN_RAW, vcan) with their dependencies, and /init.

usage: mkinitramfs.py --busybox /bin/busybox --moddir /lib/modules/VER --init tools/vm/init
                      --out initramfs.cpio.gz [--module NAME]...

Module dependencies are read from each .ko's own .modinfo section ("depends="), so the
script works on an installed kernel and on a `dpkg-deb -x` unpacked one (no modules.dep
needed).  Modules are written in load order (dependencies first) to /modules.list.
Modules built into the kernel (modules.builtin) are skipped.  Compressed modules (.ko.xz)
are decompressed here, so busybox insmod only ever sees plain .ko files.
"""
import argparse
import gzip
import io
import lzma
import os
import struct
import sys

# What the guest needs; everything these depend on is added automatically.
DEFAULT_MODULES = ["virtio_pci", "virtio_mmio", "9pnet_virtio", "9p", "overlay", "can_raw", "vcan"]


def norm(name):
    return name.replace("-", "_")


def die(msg):
    sys.stderr.write(f"mkinitramfs: {msg}\n")
    sys.exit(1)


def elf_section(data, wanted, path):
    """Return the bytes of ELF64 little-endian section `wanted` (None if absent)."""
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        die(f"'{path}' is not a 64-bit little-endian ELF module")
    shoff = struct.unpack_from("<Q", data, 0x28)[0]
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    secs = []
    for i in range(shnum):
        off = shoff + i * shentsize
        name, _typ, _flags, _addr, offset, size = struct.unpack_from("<IIQQQQ", data, off)
        secs.append((name, offset, size))
    strtab = secs[shstrndx]
    names = data[strtab[1]:strtab[1] + strtab[2]]
    for name, offset, size in secs:
        end = names.find(b"\0", name)
        if names[name:end].decode() == wanted:
            return data[offset:offset + size]
    return None


def read_module(path):
    with open(path, "rb") as f:
        data = f.read()
    if path.endswith(".xz"):
        data = lzma.decompress(data)
    elif path.endswith(".zst") or path.endswith(".gz"):
        if path.endswith(".gz"):
            data = gzip.decompress(data)
        else:
            die(f"'{path}': zstd-compressed modules are not supported (expected .ko or .ko.xz)")
    return data


def depends(data, path):
    info = elf_section(data, ".modinfo", path)
    if info is None:
        die(f"'{path}' has no .modinfo section")
    for item in info.split(b"\0"):
        if item.startswith(b"depends="):
            val = item[len(b"depends="):].decode()
            return [norm(x) for x in val.split(",") if x]
    return []


def index_modules(moddir):
    index = {}
    for root, _dirs, files in os.walk(moddir):
        for fn in files:
            for ext in (".ko", ".ko.xz", ".ko.gz", ".ko.zst"):
                if fn.endswith(ext):
                    index.setdefault(norm(fn[: -len(ext)]), os.path.join(root, fn))
    return index


def builtin_modules(moddir):
    out = set()
    path = os.path.join(moddir, "modules.builtin")
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                out.add(norm(os.path.basename(line.strip()).split(".ko")[0]))
    return out


def resolve(wanted, index, builtin):
    """Dependencies first; explicit stack (no recursion), cycles reported."""
    order, done, blobs = [], set(), {}
    for top in wanted:
        stack = [(norm(top), False)]
        onpath = set()
        while stack:
            name, expanded = stack.pop()
            if name in done:
                continue
            if expanded:
                onpath.discard(name)
                done.add(name)
                order.append(name)
                continue
            if name in builtin:
                done.add(name)
                continue
            if name not in index:
                die(f"module '{name}' (needed for '{top}') not found under the kernel's module folder")
            if name in onpath:
                die(f"module dependency cycle at '{name}'")
            onpath.add(name)
            data = read_module(index[name])
            blobs[name] = data
            stack.append((name, True))
            for dep in reversed(depends(data, index[name])):
                if dep not in done:
                    stack.append((dep, False))
    return order, blobs


class Cpio:
    """Minimal writer for the kernel's 'newc' initramfs format."""

    def __init__(self):
        self.buf = io.BytesIO()
        self.ino = 1

    def _entry(self, name, mode, data=b"", nlink=1):
        name_b = name.encode() + b"\0"
        hdr = "070701" + "".join(
            f"{v:08x}" for v in (self.ino, mode, 0, 0, nlink, 0, len(data), 0, 0, 0, 0, len(name_b), 0)
        )
        self.ino += 1
        self.buf.write(hdr.encode() + name_b)
        self.buf.write(b"\0" * ((4 - (110 + len(name_b)) % 4) % 4))
        self.buf.write(data)
        self.buf.write(b"\0" * ((4 - len(data) % 4) % 4))

    def dir(self, name):
        self._entry(name, 0o040755, nlink=2)

    def file(self, name, data, mode=0o644):
        self._entry(name, 0o100000 | mode, data)

    def symlink(self, name, target):
        self._entry(name, 0o120777, target.encode())

    def finish(self):
        self._entry("TRAILER!!!", 0)
        return self.buf.getvalue()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--busybox", required=True)
    ap.add_argument("--moddir", required=True)
    ap.add_argument("--init", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--module", action="append", default=None,
                    help="top-level module to include (default: %s)" % " ".join(DEFAULT_MODULES))
    args = ap.parse_args()

    for p, what in ((args.busybox, "busybox"), (args.init, "init script")):
        if not os.path.isfile(p):
            die(f"{what} '{p}' not found")
    if not os.path.isdir(args.moddir):
        die(f"kernel module folder '{args.moddir}' not found")
    with open(args.busybox, "rb") as f:
        busybox = f.read()
    if elf_section(busybox, ".interp", args.busybox) is not None:
        die(f"'{args.busybox}' is dynamically linked; install busybox-static")
    with open(args.init, "rb") as f:
        init = f.read()

    order, blobs = resolve(args.module or DEFAULT_MODULES, index_modules(args.moddir),
                           builtin_modules(args.moddir))
    cp = Cpio()
    for d in ("bin", "dev", "proc", "sys", "job", "newroot", "lib", "lib/modules"):
        cp.dir(d)
    cp.file("bin/busybox", busybox, 0o755)
    cp.symlink("bin/sh", "busybox")
    cp.file("init", init, 0o755)
    for name in order:
        cp.file(f"lib/modules/{name}.ko", blobs[name])
    cp.file("modules.list", ("\n".join(order) + "\n").encode())
    data = gzip.compress(cp.finish(), compresslevel=6, mtime=0)
    tmp = args.out + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, args.out)
    sys.stderr.write(f"mkinitramfs: {args.out}: {len(data)} bytes, modules: {' '.join(order)}\n")


if __name__ == "__main__":
    main()
