#!/usr/bin/env python3
"""Read an ILC table file (firmware/core/ilc_persist.h, format version 2).

Checks it as the firmware does (length, magic, version, header size, cell count, CRC-32),
prints a summary, and optionally writes the cells as CSV or the learned correction
Δf̄(i,j) + g·e(i,j) as a heat map over (q2, θr) (the paper's Fig. 5).

usage: ilc_table.py FILE [--csv OUT.csv] [--png OUT.png] [--gain G]
Exit status: 0 valid, 1 refused (the reason on stderr), 2 usage error.
"""
import argparse
import math
import struct
import sys
import zlib

HEADER = struct.Struct("<4sHHHHiiiiIIIiHH")  # 48 bytes
CELL = struct.Struct("<IiiI")  # 16 bytes
VERSION = 2  # 1: before the learner's lead and Q-filter (bytes 44..47 were reserved)
CELLS_MAX = 1920


class TableError(Exception):
    pass


def parse(data):
    """Return (header dict, list of cells) or raise TableError naming what is wrong."""
    if len(data) < HEADER.size + 4:
        raise TableError(f"truncated: {len(data)} bytes, expected at least {HEADER.size + 4}")
    (magic, version, hsize, n1, n2, q2min, q2max, l1, l2, n, reps, faulted, lam,
     lead, qf_len) = HEADER.unpack_from(data, 0)
    if magic != b"ILCT":
        raise TableError(f"not an ILC table: magic {magic!r}, expected b'ILCT'")
    if version != VERSION:
        hint = " (version 1: learned without the lead/Q-filter fields)" if version == 1 else ""
        raise TableError(f"format version {version}, expected {VERSION}{hint}")
    if hsize != HEADER.size:
        raise TableError(f"header size {hsize}, expected {HEADER.size}")
    if n > CELLS_MAX:
        raise TableError(f"{n} cells, at most {CELLS_MAX}")
    body = HEADER.size + CELL.size * n
    if len(data) != body + 4:
        raise TableError(f"{len(data)} bytes, expected {body + 4} for {n} cells")
    stored = struct.unpack_from("<I", data, body)[0]
    computed = zlib.crc32(data[:body]) & 0xFFFFFFFF
    if stored != computed:
        raise TableError(f"CRC-32 mismatch: stored 0x{stored:08x}, computed 0x{computed:08x}")
    hdr = dict(n1=n1, n2=n2, q2_min_rad=q2min * math.pi / 2**31,
               q2_max_rad=q2max * math.pi / 2**31, l1_m=l1 / 2**24, l2_m=l2 / 2**24,
               cells=n, reps_learned=reps, reps_faulted=faulted, lam=lam / 65536,
               lead_ticks=lead, qf_len=qf_len)
    cells = []
    for k in range(n):
        key, df, e, w = CELL.unpack_from(data, HEADER.size + CELL.size * k)
        if key == 0 or key > (n1 + 2) * n2:
            raise TableError(f"cell {k}: key {key} out of range 1..{(n1 + 2) * n2}")
        i, j = divmod(key - 1, n2)
        cells.append(dict(i=i, j=j, df=df / 2**24, e=e / 2**24, w=w / 65536))
    return hdr, cells


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file")
    ap.add_argument("--csv", help="write the cells: i, j, q2 [rad], thetar [rad], df, e, w")
    ap.add_argument("--png", help="heat map of df + g·e over (q2, thetar) (needs matplotlib)")
    ap.add_argument("--gain", type=float, default=0.5, help="g for the heat map (default 0.5)")
    args = ap.parse_args(argv)
    try:
        with open(args.file, "rb") as f:
            data = f.read()
    except OSError as exc:
        print(f"ilc_table: {args.file}: {exc.strerror}", file=sys.stderr)
        return 1
    try:
        hdr, cells = parse(data)
    except TableError as exc:
        print(f"ilc_table: {args.file}: refused: {exc}", file=sys.stderr)
        return 1
    print(f"{args.file}: {hdr['cells']} cells, grid {hdr['n1']} x {hdr['n2']} over q2 "
          f"[{math.degrees(hdr['q2_min_rad']):.2f}, {math.degrees(hdr['q2_max_rad']):.2f}] deg, "
          f"l1 = {hdr['l1_m']:.4f} m, l2 = {hdr['l2_m']:.4f} m, "
          f"{hdr['reps_learned']} repetitions learned, {hdr['reps_faulted']} faulted, "
          f"lambda {hdr['lam']:.3f}, lead {hdr['lead_ticks']} ticks, Q-filter M {hdr['qf_len']}")
    span = hdr["q2_max_rad"] - hdr["q2_min_rad"]

    def q2_of(i):
        return hdr["q2_min_rad"] + i / hdr["n1"] * span

    def tr_of(j):
        return j / hdr["n2"] * 2 * math.pi

    if cells:
        r = [c["df"] + args.gain * c["e"] for c in cells]
        print(f"correction df + g*e: min {min(r):.4f} N, max {max(r):.4f} N; "
              f"weights {min(c['w'] for c in cells):.3f} .. {max(c['w'] for c in cells):.1f}")
    if args.csv:
        with open(args.csv, "w", encoding="utf-8") as f:
            f.write("i,j,q2_rad,thetar_rad,df_n,e_n,w\n")
            for c in cells:
                f.write(f"{c['i']},{c['j']},{q2_of(c['i']):.6f},{tr_of(c['j']):.6f},"
                        f"{c['df']:.7f},{c['e']:.7f},{c['w']:.5f}\n")
    if args.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 5))
        sc = ax.scatter([math.degrees(tr_of(c["j"])) for c in cells],
                        [math.degrees(q2_of(c["i"])) for c in cells],
                        c=[c["df"] + args.gain * c["e"] for c in cells], s=4, marker="s",
                        cmap="coolwarm")
        fig.colorbar(sc, label="learned correction df + g·e [N]")
        ax.set_xlabel("θr = θ − q1 [deg]")
        ax.set_ylabel("q2 [deg]")
        ax.set_title(f"ILC table: {hdr['cells']} cells, {hdr['reps_learned']} repetitions")
        fig.tight_layout()
        fig.savefig(args.png, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
