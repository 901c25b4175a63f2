#!/usr/bin/env python3
"""gen_codec.py — generate the allocation-free C codec of the scara-fc CAN bus from its DBC.

    tools/gen_codec.py hil/bus/scara.dbc --out-dir build/gen/bus

writes, into the output folder:
  canmsg.h / canmsg.c    the codec, the bus library's portable half with can_e2e.c (hil/bus,
                         libbus.a; C11 under the core's rules: no heap, no float, no
                         globals except static const tables): per message a struct of raw
                         signal values, pack / unpack with length and range checks, encode
                         (pack + E2E CRC) and decode (E2E check + unpack), a message table.
  canmsg_dispatch.h / .c a generic by-index front end (raw values as int64 arrays) for tools
                         and tests; not portable (the bus library's host half, libbusio.a).

The DBC parser here is deliberately independent of cantools: tests/hil/test_codec_cantools.py
checks the generated C against cantools' reading of the same file, so a bug in either shows.
Stdlib only (runs at build time before any virtualenv exists).

Supported DBC subset (anything else is refused with file:line and the reason): standard
11-bit ids, Intel (little-endian) signals, no multiplexing, integer raw values up to 32 bits,
the attributes GenMsgCycleTime, GenMsgSendType, GenMsgDelayTime, VFrameFormat, CANFD_BRS,
E2E_DataID, E2E_MaxDeltaCounter, Baudrate, BaudrateCANFD.

E2E: a frame with an E2E_DataID carries CRC at bits 0|8 and Alive at 8|4 (can_e2e.h); encode
adds the protection, decode checks it.  E2E_DataID 0 = no E2E, allowed only for the CANopen
frames whose layout CiA 301 fixes (NMT 0x000, SYNC 0x080, heartbeats 0x701..0x77F): their
encode / decode are pack / unpack (the e2e arguments are not touched, the status is OK).
"""
import argparse
import math
import os
import re
import sys
from fractions import Fraction

FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


class DbcError(Exception):
    pass


class Signal:
    def __init__(self, name, start, length, little, signed, factor, offset, vmin, vmax, unit,
                 line, factor_text, offset_text):
        self.name, self.start, self.length = name, start, length
        self.little, self.signed = little, signed
        self.factor, self.offset, self.vmin, self.vmax = factor, offset, vmin, vmax
        self.factor_text, self.offset_text = factor_text, offset_text
        self.unit, self.line = unit, line
        self.choices = {}
        self.comment = ''


class Message:
    def __init__(self, frame_id, name, length, sender, line):
        self.frame_id, self.name, self.length, self.sender, self.line = (
            frame_id, name, length, sender, line)
        self.signals = []
        self.attrs = {}
        self.comment = ''


class Dbc:
    def __init__(self):
        self.messages = []
        self.nodes = []
        self.attr_defs = {}      # name -> (object type, kind, enum values or None)
        self.attr_defaults = {}  # name -> value
        self.global_attrs = {}


_SG_RE = re.compile(
    r'^SG_\s+(\w+)\s*(\w+)?\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*'
    r'\(\s*([-+0-9.eE]+)\s*,\s*([-+0-9.eE]+)\s*\)\s*'
    r'\[\s*([-+0-9.eE]+)\s*\|\s*([-+0-9.eE]+)\s*\]\s*"([^"]*)"\s*(.*)$')
_BO_RE = re.compile(r'^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+(\w+)\s*$')
_TOKEN_RE = re.compile(r'"((?:[^"\\]|\\.)*)"|([^\s;"]+)|(;)')


def _tokens(text):
    out = []
    for m in _TOKEN_RE.finditer(text):
        if m.group(1) is not None:
            out.append(('str', m.group(1)))
        elif m.group(2) is not None:
            out.append(('word', m.group(2)))
    return out


def parse_dbc(path):
    with open(path, encoding='utf-8') as f:
        lines = f.read().split('\n')
    db = Dbc()
    by_id = {}
    msg = None
    i = 0

    def err(line_no, why):
        raise DbcError(f'{path}:{line_no}: {why}')

    while i < len(lines):
        line_no = i + 1
        raw = lines[i]
        s = raw.strip()
        i += 1
        if not s:
            msg = None if not raw.startswith(' ') else msg
            continue
        if s.startswith('BO_ '):
            m = _BO_RE.match(s)
            if not m:
                err(line_no, f'cannot read message definition "{s}" '
                             '(expected: BO_ <id> <Name>: <length> <Sender>)')
            fid, name, length, sender = int(m.group(1)), m.group(2), int(m.group(3)), m.group(4)
            if fid & 0x80000000:
                err(line_no, f'message {name}: extended (29-bit) id 0x{fid & 0x1FFFFFFF:X} '
                             'is not supported (expected an 11-bit id 0..0x7FF)')
            if fid > 0x7FF:
                err(line_no, f'message {name}: id {fid} out of range (expected 0..0x7FF)')
            if fid in by_id:
                err(line_no, f'message {name}: id 0x{fid:X} already used by {by_id[fid].name}')
            if any(x.name == name for x in db.messages):
                err(line_no, f'message name {name} defined twice')
            msg = Message(fid, name, length, sender, line_no)
            by_id[fid] = msg
            db.messages.append(msg)
            continue
        if s.startswith('SG_ '):
            if msg is None:
                err(line_no, 'signal outside a message (SG_ must follow its BO_ line)')
            m = _SG_RE.match(s)
            if not m:
                err(line_no, f'cannot read signal definition "{s}"')
            if m.group(2):
                err(line_no, f'signal {m.group(1)}: multiplexing ("{m.group(2)}") '
                             'is not supported')
            try:
                sig = Signal(m.group(1), int(m.group(3)), int(m.group(4)), m.group(5) == '1',
                             m.group(6) == '-', Fraction(m.group(7)), Fraction(m.group(8)),
                             Fraction(m.group(9)), Fraction(m.group(10)), m.group(11), line_no,
                             m.group(7), m.group(8))
            except (ValueError, ZeroDivisionError) as e:
                err(line_no, f'signal {m.group(1)}: bad number ({e})')
            if any(x.name == sig.name for x in msg.signals):
                err(line_no, f'signal {sig.name} defined twice in {msg.name}')
            msg.signals.append(sig)
            continue
        if s.startswith('BU_:') or s.startswith('BU_ '):
            db.nodes = s.split(':', 1)[1].split()
            continue
        head = s.split(None, 1)[0]
        # (the NS_ block lists the same keywords indented: statements start in column 0)
        if head in ('CM_', 'BA_DEF_', 'BA_DEF_DEF_', 'BA_', 'VAL_') and not raw[0].isspace():
            # statements end with ';' outside a string; they may span lines
            text, start = s, line_no
            while not _complete(text):
                if i >= len(lines):
                    err(start, f'{head} statement not terminated by ";"')
                text += '\n' + lines[i]
                i += 1
            _statement(db, by_id, head, _tokens(text), start, err)
            msg = None
            continue
        # VERSION, NS_ block, BS_, and the rest are not needed by the codec
    _defaults_and_checks(db, path)
    return db


def _complete(text):
    in_str = False
    prev = ''
    for ch in text:
        if ch == '"' and prev != '\\':
            in_str = not in_str
        elif ch == ';' and not in_str:
            return True
        prev = ch
    return False


def _statement(db, by_id, head, toks, line_no, err):
    vals = [t for _, t in toks[1:]]
    kinds = [k for k, _ in toks[1:]]
    if head == 'CM_':
        if len(vals) >= 3 and vals[0] == 'BO_':
            m = by_id.get(int(vals[1]))
            if m:
                m.comment = vals[2]
        elif len(vals) >= 4 and vals[0] == 'SG_':
            m = by_id.get(int(vals[1]))
            if m:
                for sg in m.signals:
                    if sg.name == vals[2]:
                        sg.comment = vals[3]
        return
    if head == 'BA_DEF_':
        if kinds[0] == 'str':
            obj, name, rest = '', vals[0], vals[1:]
        else:
            obj, name, rest = vals[0], vals[1], vals[2:]
        kind = rest[0] if rest else ''
        enum = [v.strip(',') for v in rest[1:] if v.strip(',')] if kind == 'ENUM' else None
        if kind == 'ENUM':
            enum = [v for _, v in toks[1:] if _ == 'str'][1:]
        db.attr_defs[name] = (obj, kind, enum)
        return
    if head == 'BA_DEF_DEF_':
        db.attr_defaults[vals[0]] = vals[1] if len(vals) > 1 else ''
        return
    if head == 'BA_':
        name = vals[0]
        if len(vals) == 2:
            db.global_attrs[name] = vals[1]
        elif vals[1] == 'BO_':
            m = by_id.get(int(vals[2]))
            if m is None:
                err(line_no, f'attribute {name} for unknown message id {vals[2]}')
            m.attrs[name] = vals[3]
        return
    if head == 'VAL_':
        m = by_id.get(int(vals[0]))
        if m is None:
            err(line_no, f'value table for unknown message id {vals[0]}')
        sig = next((x for x in m.signals if x.name == vals[1]), None)
        if sig is None:
            err(line_no, f'value table for unknown signal {m.name}.{vals[1]}')
        pairs = vals[2:]
        for k in range(0, len(pairs) - 1, 2):
            sig.choices[int(pairs[k])] = pairs[k + 1]
        return


def _attr(db, msg, name):
    v = msg.attrs.get(name, db.attr_defaults.get(name))
    d = db.attr_defs.get(name)
    if v is not None and d and d[1] == 'ENUM' and d[2]:
        # an ENUM attribute is stored as the index of its value (or the value itself)
        try:
            v = d[2][int(v)]
        except (ValueError, IndexError):
            pass
    return v


def _canopen_fixed_layout(frame_id):
    """NMT, SYNC, heartbeat: the CANopen frames whose payload CiA 301 fixes."""
    return frame_id in (0x000, 0x080) or 0x701 <= frame_id <= 0x77F


def _c_ident(name):
    s = re.sub(r'(?<=[a-z0-9])([A-Z])', r'_\1', name)
    s = re.sub(r'(?<=[A-Z])([A-Z][a-z])', r'_\1', s)
    return re.sub(r'_+', '_', s).lower()


def _defaults_and_checks(db, path):
    data_ids = {}
    for m in db.messages:
        def err(why, line=m.line):
            raise DbcError(f'{path}:{line}: message {m.name}: {why}')
        fmt = _attr(db, m, 'VFrameFormat') or 'StandardCAN'
        if fmt not in ('StandardCAN', 'StandardCAN_FD'):
            err(f'VFrameFormat "{fmt}" not supported (expected StandardCAN or StandardCAN_FD)')
        m.fd = fmt == 'StandardCAN_FD'
        m.brs = m.fd and str(_attr(db, m, 'CANFD_BRS') or '1') == '1'
        if m.fd and m.length not in FD_LENGTHS:
            err(f'length {m.length} is not a CAN FD length (expected one of {FD_LENGTHS})')
        if not m.fd and m.length > 8:
            err(f'length {m.length} > 8 for a classic CAN frame')
        m.cycle_ms = int(_attr(db, m, 'GenMsgCycleTime') or 0)
        m.delay_ms = int(_attr(db, m, 'GenMsgDelayTime') or 0)
        send = _attr(db, m, 'GenMsgSendType') or ('Cyclic' if m.cycle_ms else 'Event')
        m.cyclic = send == 'Cyclic'
        if m.cyclic and m.cycle_ms <= 0:
            err('GenMsgSendType is Cyclic but GenMsgCycleTime is 0 (expected a cycle in ms)')
        if not m.cyclic and m.delay_ms <= 0:
            err('event frame without GenMsgDelayTime (its minimum spacing in ms, needed for '
                'the bus load)')
        m.data_id = int(_attr(db, m, 'E2E_DataID') or 0)
        m.max_delta = int(_attr(db, m, 'E2E_MaxDeltaCounter') or 2)
        if not 1 <= m.max_delta <= 15:
            err(f'E2E_MaxDeltaCounter {m.max_delta} outside 1..15')
        m.e2e = m.data_id != 0
        if m.data_id > 0xFFFF:
            err(f'E2E_DataID {m.data_id} invalid (expected a unique 16-bit value)')
        if not m.e2e and not _canopen_fixed_layout(m.frame_id):
            err(f'E2E_DataID 0 (no E2E) on id 0x{m.frame_id:03X}: only the CANopen frames NMT '
                '(0x000), SYNC (0x080) and heartbeat (0x701..0x77F) may go without E2E '
                '(expected a unique 16-bit data id, not 0)')
        if m.e2e and m.data_id in data_ids:
            err(f'E2E_DataID 0x{m.data_id:04X} already used by {data_ids[m.data_id]}')
        data_ids[m.data_id] = m.name
        if m.sender not in db.nodes:
            err(f'sender {m.sender} is not a node of BU_ ({", ".join(db.nodes)})')
        m.c = _c_ident(m.name)
        used = [None] * (8 * m.length)
        for sg in m.signals:
            def serr(why):
                raise DbcError(f'{path}:{sg.line}: signal {m.name}.{sg.name}: {why}')
            sg.c = _c_ident(sg.name)
            if not sg.little:
                serr('Motorola (big-endian) byte order is not supported (expected @1)')
            if not 1 <= sg.length <= 32:
                serr(f'length {sg.length} outside 1..32')
            if sg.start + sg.length > 8 * m.length:
                serr(f'bits {sg.start}..{sg.start + sg.length - 1} beyond the frame '
                     f'({8 * m.length} bits)')
            for b in range(sg.start, sg.start + sg.length):
                if used[b]:
                    serr(f'bit {b} overlaps signal {used[b]}')
                used[b] = sg.name
            if sg.factor == 0:
                serr('factor 0')
            lo_bits = -(1 << (sg.length - 1)) if sg.signed else 0
            hi_bits = (1 << (sg.length - 1)) - 1 if sg.signed else (1 << sg.length) - 1
            a = (sg.vmin - sg.offset) / sg.factor
            b = (sg.vmax - sg.offset) / sg.factor
            lo, hi = (a, b) if a <= b else (b, a)
            sg.raw_min = max(lo_bits, math.ceil(lo))
            sg.raw_max = min(hi_bits, math.floor(hi))
            sg.bits_min, sg.bits_max = lo_bits, hi_bits
            if sg.raw_min > sg.raw_max:
                serr(f'range [{sg.vmin}, {sg.vmax}] holds no raw value of a {sg.length}-bit '
                     f'signal with factor {sg.factor_text}')
            for v in sg.choices:
                if not sg.raw_min <= v <= sg.raw_max:
                    serr(f'value table entry {v} outside the range [{sg.raw_min}, {sg.raw_max}]')
        names = {sg.name: sg for sg in m.signals}
        crc, alive = names.get('CRC'), names.get('Alive')
        if not m.e2e:
            if crc or alive:
                err('a frame without E2E (E2E_DataID 0) must not have CRC or Alive signals')
        elif not (crc and crc.start == 0 and crc.length == 8 and not crc.signed):
            err('every frame with E2E must carry CRC at bits 0|8 unsigned (E2E layout, see '
                'can_e2e.h)')
        elif not (alive and alive.start == 8 and alive.length == 4 and not alive.signed):
            err('every frame with E2E must carry Alive at bits 8|4 unsigned (E2E layout, see '
                'can_e2e.h)')
        cs = set()
        for sg in m.signals:
            if sg.c in cs:
                raise DbcError(f'{path}:{sg.line}: signal {m.name}.{sg.name}: C name {sg.c} '
                               'clashes with another signal')
            cs.add(sg.c)
    db.bitrate = int(db.global_attrs.get('Baudrate', db.attr_defaults.get('Baudrate', 500000)))
    db.data_bitrate = int(db.global_attrs.get('BaudrateCANFD',
                                              db.attr_defaults.get('BaudrateCANFD', 0)) or 0)


# ---------------------------------------------------------------- C generation ----------------

def _ctype(sg):
    for w in (8, 16, 32):
        if sg.length <= w:
            return f'int{w}_t' if sg.signed else f'uint{w}_t'
    raise AssertionError


def _type_range(sg):
    w = int(re.search(r'\d+', _ctype(sg)).group())
    return (-(1 << (w - 1)), (1 << (w - 1)) - 1) if sg.signed else (0, (1 << w) - 1)


def _lit(v, signed):
    if signed:
        if v == -(1 << 31):
            return '(-2147483647 - 1)'
        return f'{v}'
    return f'{v}u'


def _phys_text(sg):
    f = sg.factor_text
    o = sg.offset_text
    unit = f' [{sg.unit}]' if sg.unit else ''
    if sg.factor == 1 and sg.offset == 0:
        return f'raw{unit}'
    return f'raw x {f} + {o}{unit}' if sg.offset != 0 else f'raw x {f}{unit}'


def _range_conds(sg, acc):
    """C conditions that are true when the field is out of range (empty if none possible)."""
    t_lo, t_hi = _type_range(sg)
    conds = []
    if sg.choices:
        vals = sorted(sg.choices)
        inner = ' && '.join(f'{acc} != {_lit(v, sg.signed)}' for v in vals)
        return [f'({inner})']
    if sg.raw_min > t_lo:
        conds.append(f'{acc} < {_lit(sg.raw_min, sg.signed)}')
    if sg.raw_max < t_hi:
        conds.append(f'{acc} > {_lit(sg.raw_max, sg.signed)}')
    return conds


def _pack_code(sg, var):
    out = []
    if sg.signed:
        out.append(f'    u = (uint32_t){var} & 0x{(1 << sg.length) - 1:X}u;')
    else:
        out.append(f'    u = (uint32_t){var};')
    b = 0
    while b < sg.length:
        pos = sg.start + b
        byte, bit = pos // 8, pos % 8
        chunk = min(8 - bit, sg.length - b)
        mask = (1 << chunk) - 1
        expr = f'(u >> {b}u)' if b else 'u'
        shifted = f'(({expr} & 0x{mask:X}u) << {bit}u)' if bit else f'({expr} & 0x{mask:X}u)'
        out.append(f'    buf[{byte}] = (uint8_t)(buf[{byte}] | {shifted});')
        b += chunk
    return out


def _unpack_code(sg, var):
    out = ['    u = 0u;']
    b = 0
    while b < sg.length:
        pos = sg.start + b
        byte, bit = pos // 8, pos % 8
        chunk = min(8 - bit, sg.length - b)
        mask = (1 << chunk) - 1
        part = f'((uint32_t)buf[{byte}] >> {bit}u)' if bit else f'(uint32_t)buf[{byte}]'
        part = f'({part} & 0x{mask:X}u)'
        out.append(f'    u |= {part} << {b}u;' if b else f'    u |= {part};')
        b += chunk
    t = _ctype(sg)
    if sg.signed:
        sign = 1 << (sg.length - 1)
        # two's complement from the raw bits without implementation-defined conversions
        out.append(f'    {var} = (u & 0x{sign:X}u) ? ({t})((int32_t)(u ^ 0x{sign:X}u) - '
                   f'{_lit(sign, True)}) : ({t})u;')
        if sg.length == 32:
            out[-1] = (f'    {var} = (u & 0x80000000u) ? (int32_t)((int32_t)(u & 0x7FFFFFFFu) - '
                       f'2147483647 - 1) : (int32_t)u;')
    else:
        out.append(f'    {var} = ({t})u;')
    return out


def generate(db, dbc_name):
    msgs = db.messages
    H, C, DH, DC = [], [], [], []
    banner = (f'/* GENERATED by tools/gen_codec.py from {dbc_name}; do not edit. '
              'Regenerated by the build. */')
    H += [banner,
          '/*',
          ' * canmsg.h — codec of the scara-fc CAN bus (one struct per DBC message, raw signal',
          ' * values; phys = raw x factor + offset is noted per field).',
          ' *',
          ' * pack / unpack check the length and every field\'s range (DBC [min|max], or the value',
          ' * table where the signal has one) and write nothing on error (unpack leaves *m',
          ' * untouched, pack leaves buf untouched).  encode = pack + E2E (alive counter from',
          ' * m->alive, CRC computed; m->crc is ignored).  decode = E2E check (can_e2e_check with',
          ' * the message\'s data id, length and max counter delta) + unpack.  The CANopen frames',
          ' * without E2E (CANMSG_<NAME>_E2E 0: data id 0): encode = pack, decode = unpack (e2e',
          ' * state untouched, status CAN_E2E_OK).',
          ' *',
          ' * Scaling and overflow: integer bit moves only (32-bit accumulator, every signal is',
          ' * at most 32 bits); no arithmetic on values, so nothing can overflow.',
          ' */',
          '#ifndef SCARA_CANMSG_H', '#define SCARA_CANMSG_H', '',
          '#include <stdbool.h>', '#include <stddef.h>', '#include <stdint.h>', '',
          '#include "can_e2e.h"', '',
          '#ifdef __cplusplus', 'extern "C" {', '#endif', '',
          f'#define CANMSG_BITRATE {db.bitrate}u /* nominal (arbitration) bit rate [bit/s] */',
          f'#define CANMSG_DATA_BITRATE {db.data_bitrate}u /* CAN FD data-phase bit rate [bit/s] */',
          f'#define CANMSG_COUNT {len(msgs)}u',
          f'#define CANMSG_MAX_LEN {max(m.length for m in msgs)}u', '',
          'typedef enum {', '    CANMSG_OK = 0,',
          '    CANMSG_ERR_LENGTH = -1, /* wrong frame length or buffer too small */',
          '    CANMSG_ERR_RANGE = -2,  /* a signal outside its DBC range or value table */',
          '    CANMSG_ERR_E2E = -3     /* CRC or alive counter rejected (see the e2e status) */',
          '} canmsg_status_t;', '',
          'typedef struct {',
          '    const char *name;   /* DBC signal name */',
          '    const char *unit;',
          '    const char *factor; /* as written in the DBC */',
          '    const char *offset;',
          '    uint8_t start;      /* Intel start bit (LSB) */',
          '    uint8_t length;     /* [bits] */',
          '    bool is_signed;',
          '    int64_t raw_min;    /* accepted raw range (value tables: min..max of the table) */',
          '    int64_t raw_max;',
          '} canmsg_signal_info_t;', '',
          'typedef struct {',
          '    uint32_t id;          /* 11-bit CAN id */',
          '    const char *name;     /* DBC message name */',
          '    const char *sender;   /* DBC node */',
          '    uint8_t len;          /* [bytes] */',
          '    bool fd;              /* CAN FD frame format */',
          '    bool brs;             /* CAN FD bit-rate switch */',
          '    bool cyclic;',
          '    uint16_t cycle_ms;    /* cycle time (cyclic) [ms] */',
          '    uint16_t delay_ms;    /* minimum spacing (event frames) [ms] */',
          '    can_e2e_config_t e2e; /* data id (0: no E2E, a CANopen frame), length, max counter delta */',
          '    uint8_t n_signals;',
          '    const canmsg_signal_info_t *signals;',
          '} canmsg_info_t;', '',
          'typedef enum {']
    for k, m in enumerate(msgs):
        H.append(f'    CANMSG_IDX_{m.c.upper()} = {k},')
    H += ['} canmsg_index_t;', '',
          '/* canmsg_info: the message table entry of index idx (idx < CANMSG_COUNT), else NULL. */',
          'const canmsg_info_t *canmsg_info(uint32_t idx);',
          '/* canmsg_find: the index of CAN id `id`, or -1 if the DBC has no such frame. */',
          'int canmsg_find(uint32_t id);',
          '/* canmsg_get_raw: raw value of signal sig of message idx from a frame of that message',
          ' * (no checks beyond idx/sig bounds: returns 0 for bad indices). */',
          'int64_t canmsg_get_raw(uint32_t idx, uint32_t sig, const uint8_t *buf);', '']
    C += [banner, '#include "canmsg.h"', '']

    for k, m in enumerate(msgs):
        u = m.c.upper()
        H.append(f'/* ---- {m.name}: id 0x{m.frame_id:03X}, {m.length} bytes, '
                 f'{"CAN FD" if m.fd else "classic"}, sent by {m.sender}, '
                 + (f'every {m.cycle_ms} ms' if m.cyclic else f'event, >= {m.delay_ms} ms apart')
                 + ' */')
        if m.comment:
            H.append(f'/* {m.comment} */')
        H += [f'#define CANMSG_{u}_ID 0x{m.frame_id:03X}u',
              f'#define CANMSG_{u}_LEN {m.length}u',
              f'#define CANMSG_{u}_CYCLE_MS {m.cycle_ms}u',
              f'#define CANMSG_{u}_DATA_ID 0x{m.data_id:04X}u',
              f'#define CANMSG_{u}_E2E {1 if m.e2e else 0} /* E2E protected (CRC + alive counter) */',
              f'#define CANMSG_{u}_MAX_DELTA {m.max_delta}u']
        for sg in m.signals:
            for v, txt in sorted(sg.choices.items()):
                H.append(f'#define CANMSG_{u}_{sg.c.upper()}_{_c_ident(txt).upper()} '
                         f'{_lit(v, sg.signed)}')
        H.append('typedef struct {')
        for sg in m.signals:
            H.append(f'    {_ctype(sg)} {sg.c}; /* {sg.name}: {_phys_text(sg)}, raw '
                     f'{sg.raw_min}..{sg.raw_max} */')
        H.append(f'}} canmsg_{m.c}_t;')
        H += [f'int canmsg_{m.c}_check(const canmsg_{m.c}_t *m);',
              f'canmsg_status_t canmsg_{m.c}_pack(uint8_t *buf, size_t cap, const canmsg_{m.c}_t *m);',
              f'canmsg_status_t canmsg_{m.c}_unpack(canmsg_{m.c}_t *m, const uint8_t *buf, size_t len);',
              f'canmsg_status_t canmsg_{m.c}_encode(uint8_t *buf, size_t cap, const canmsg_{m.c}_t *m);',
              f'canmsg_status_t canmsg_{m.c}_decode(canmsg_{m.c}_t *m, const uint8_t *buf, size_t len,',
              f'                                   can_e2e_state_t *e2e, can_e2e_status_t *e2e_status);',
              '']

        # signal table
        C.append(f'static const canmsg_signal_info_t sig_{m.c}[{len(m.signals)}] = {{')
        for sg in m.signals:
            C.append(f'    {{"{sg.name}", "{sg.unit}", "{sg.factor_text}", "{sg.offset_text}", '
                     f'{sg.start}u, {sg.length}u, {"true" if sg.signed else "false"}, '
                     f'INT64_C({sg.raw_min}), INT64_C({sg.raw_max})}},')
        C += ['};', '']
        # check
        C += ['/* The index of the first field outside its range, or -1. */',
              f'int canmsg_{m.c}_check(const canmsg_{m.c}_t *m)', '{']
        any_check = False
        for j, sg in enumerate(m.signals):
            conds = _range_conds(sg, f'm->{sg.c}')
            if conds:
                any_check = True
                C += [f'    if ({" || ".join(conds)}) {{', f'        return {j};', '    }']
        if not any_check:
            C.append('    (void)m;')
        C += ['    return -1;', '}', '']
        # pack
        C += [f'canmsg_status_t canmsg_{m.c}_pack(uint8_t *buf, size_t cap, const canmsg_{m.c}_t *m)',
              '{', f'    if (cap < CANMSG_{u}_LEN) {{', '        return CANMSG_ERR_LENGTH;', '    }',
              f'    if (canmsg_{m.c}_check(m) >= 0) {{', '        return CANMSG_ERR_RANGE;', '    }',
              '    uint32_t u;',
              f'    for (size_t i = 0; i < CANMSG_{u}_LEN; i++) {{', '        buf[i] = 0u;', '    }']
        for sg in m.signals:
            C += _pack_code(sg, f'm->{sg.c}')
        C += ['    return CANMSG_OK;', '}', '']
        # unpack
        C += [f'canmsg_status_t canmsg_{m.c}_unpack(canmsg_{m.c}_t *m, const uint8_t *buf, size_t len)',
              '{', f'    if (len != CANMSG_{u}_LEN) {{', '        return CANMSG_ERR_LENGTH;', '    }',
              f'    canmsg_{m.c}_t t;', '    uint32_t u;']
        for sg in m.signals:
            C += _unpack_code(sg, f't.{sg.c}')
        C += [f'    if (canmsg_{m.c}_check(&t) >= 0) {{', '        return CANMSG_ERR_RANGE;', '    }',
              '    *m = t;', '    return CANMSG_OK;', '}', '']
        # encode / decode
        if not m.e2e:
            C += ['/* no E2E (a CANopen frame): encode = pack, decode = unpack */',
                  f'canmsg_status_t canmsg_{m.c}_encode(uint8_t *buf, size_t cap, const canmsg_{m.c}_t *m)',
                  '{', f'    return canmsg_{m.c}_pack(buf, cap, m);', '}', '',
                  f'canmsg_status_t canmsg_{m.c}_decode(canmsg_{m.c}_t *m, const uint8_t *buf, size_t len,',
                  '                                   can_e2e_state_t *e2e, can_e2e_status_t *e2e_status)',
                  '{', '    (void)e2e;',
                  '    if (e2e_status != NULL) {', '        *e2e_status = CAN_E2E_OK;', '    }',
                  f'    return canmsg_{m.c}_unpack(m, buf, len);', '}', '']
            continue
        C += [f'canmsg_status_t canmsg_{m.c}_encode(uint8_t *buf, size_t cap, const canmsg_{m.c}_t *m)',
              '{', f'    uint8_t tmp[CANMSG_{u}_LEN];',
              f'    const canmsg_status_t s = canmsg_{m.c}_pack(tmp, sizeof tmp, m);',
              '    if (s != CANMSG_OK) {', '        return s;', '    }',
              f'    if (cap < CANMSG_{u}_LEN) {{', '        return CANMSG_ERR_LENGTH;', '    }',
              f'    (void)can_e2e_protect(CANMSG_{u}_DATA_ID, m->alive, tmp, sizeof tmp);',
              f'    for (size_t i = 0; i < CANMSG_{u}_LEN; i++) {{', '        buf[i] = tmp[i];', '    }',
              '    return CANMSG_OK;', '}', '',
              f'canmsg_status_t canmsg_{m.c}_decode(canmsg_{m.c}_t *m, const uint8_t *buf, size_t len,',
              '                                   can_e2e_state_t *e2e, can_e2e_status_t *e2e_status)',
              '{',
              f'    static const can_e2e_config_t cfg = {{CANMSG_{u}_DATA_ID, CANMSG_{u}_LEN, '
              f'CANMSG_{u}_MAX_DELTA}};',
              '    const can_e2e_status_t es = can_e2e_check(&cfg, e2e, buf, len);',
              '    if (e2e_status != NULL) {', '        *e2e_status = es;', '    }',
              '    if (!can_e2e_accepted(es)) {',
              '        return es == CAN_E2E_BAD_LENGTH ? CANMSG_ERR_LENGTH : CANMSG_ERR_E2E;',
              '    }',
              f'    return canmsg_{m.c}_unpack(m, buf, len);', '}', '']

    # message table
    C.append(f'static const canmsg_info_t canmsg_table[{len(msgs)}] = {{')
    for m in msgs:
        C.append(f'    {{0x{m.frame_id:03X}u, "{m.name}", "{m.sender}", {m.length}u, '
                 f'{"true" if m.fd else "false"}, {"true" if m.brs else "false"}, '
                 f'{"true" if m.cyclic else "false"}, {m.cycle_ms}u, {m.delay_ms}u, '
                 f'{{0x{m.data_id:04X}u, {m.length}u, {m.max_delta}u}}, {len(m.signals)}u, sig_{m.c}}},')
    C += ['};', '',
          'const canmsg_info_t *canmsg_info(uint32_t idx)', '{',
          '    return idx < CANMSG_COUNT ? &canmsg_table[idx] : NULL;', '}', '',
          'int canmsg_find(uint32_t id)', '{',
          '    for (uint32_t i = 0; i < CANMSG_COUNT; i++) {',
          '        if (canmsg_table[i].id == id) {', '            return (int)i;', '        }',
          '    }', '    return -1;', '}', '',
          'int64_t canmsg_get_raw(uint32_t idx, uint32_t sig, const uint8_t *buf)', '{',
          '    if (idx >= CANMSG_COUNT || sig >= canmsg_table[idx].n_signals) {',
          '        return 0;', '    }',
          '    const canmsg_signal_info_t *s = &canmsg_table[idx].signals[sig];',
          '    uint32_t u = 0u;',
          '    for (uint32_t b = 0; b < s->length && b < 32u; b++) {',
          '        const uint32_t pos = (uint32_t)s->start + b;',
          '        u |= (uint32_t)((buf[pos / 8u] >> (pos % 8u)) & 1u) << b;', '    }',
          '    if (s->is_signed && s->length > 0u && (u >> (s->length - 1u)) != 0u) {',
          '        return (int64_t)u - ((int64_t)1 << s->length);', '    }',
          '    return (int64_t)u;', '}']
    H += ['#ifdef __cplusplus', '}', '#endif', '', '#endif /* SCARA_CANMSG_H */']

    # dispatch (tools/tests only)
    DH += [banner,
           '/* canmsg_dispatch.h — by-index access to the typed codec: raw values as int64 arrays',
           ' * in DBC signal order.  For tools and tests (not part of the firmware core). */',
           '#ifndef SCARA_CANMSG_DISPATCH_H', '#define SCARA_CANMSG_DISPATCH_H',
           '#include "canmsg.h"', '#ifdef __cplusplus', 'extern "C" {', '#endif',
           '/* pack (encode when with_e2e) message idx from raw[]; values outside the C field',
           ' * type are reported as CANMSG_ERR_RANGE. */',
           'canmsg_status_t canmsg_dispatch_pack(uint32_t idx, const int64_t *raw, uint8_t *buf,',
           '                                     size_t cap, bool with_e2e);',
           '/* unpack message idx into raw[] (typed unpack: length and range checked). */',
           'canmsg_status_t canmsg_dispatch_unpack(uint32_t idx, const uint8_t *buf, size_t len,',
           '                                       int64_t *raw);',
           '#ifdef __cplusplus', '}', '#endif', '#endif']
    DC += [banner, '#include "canmsg_dispatch.h"', '']
    DC += ['canmsg_status_t canmsg_dispatch_pack(uint32_t idx, const int64_t *raw, uint8_t *buf,',
           '                                     size_t cap, bool with_e2e)', '{',
           '    switch (idx) {']
    for k, m in enumerate(msgs):
        DC += [f'    case {k}: {{', f'        canmsg_{m.c}_t m;']
        for j, sg in enumerate(m.signals):
            lo, hi = _type_range(sg)
            DC += [f'        if (raw[{j}] < INT64_C({lo}) || raw[{j}] > INT64_C({hi})) {{',
                   '            return CANMSG_ERR_RANGE;', '        }',
                   f'        m.{sg.c} = ({_ctype(sg)})raw[{j}];']
        DC += [f'        return with_e2e ? canmsg_{m.c}_encode(buf, cap, &m) : '
               f'canmsg_{m.c}_pack(buf, cap, &m);', '    }']
    DC += ['    default:', '        return CANMSG_ERR_LENGTH;', '    }', '}', '',
           'canmsg_status_t canmsg_dispatch_unpack(uint32_t idx, const uint8_t *buf, size_t len,',
           '                                       int64_t *raw)', '{', '    switch (idx) {']
    for k, m in enumerate(msgs):
        DC += [f'    case {k}: {{', f'        canmsg_{m.c}_t m;',
               f'        const canmsg_status_t s = canmsg_{m.c}_unpack(&m, buf, len);',
               '        if (s != CANMSG_OK) {', '            return s;', '        }']
        for j, sg in enumerate(m.signals):
            DC.append(f'        raw[{j}] = (int64_t)m.{sg.c};')
        DC += ['        return CANMSG_OK;', '    }']
    DC += ['    default:', '        return CANMSG_ERR_LENGTH;', '    }', '}']
    return ('\n'.join(H) + '\n', '\n'.join(C) + '\n', '\n'.join(DH) + '\n', '\n'.join(DC) + '\n')


def _write_if_changed(path, text):
    try:
        with open(path, encoding='utf-8') as f:
            if f.read() == text:
                return
    except FileNotFoundError:
        pass
    tmp = path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description='Generate the C codec (canmsg.[ch]) from the DBC.')
    ap.add_argument('dbc', help='the DBC file (hil/bus/scara.dbc)')
    ap.add_argument('--out-dir', required=True, help='output folder ($(BUILD)/gen/bus)')
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return e.code
    try:
        db = parse_dbc(args.dbc)
    except OSError as e:
        print(f'gen_codec: {args.dbc}: {e.strerror}', file=sys.stderr)
        return 1
    except DbcError as e:
        print(f'gen_codec: {e}', file=sys.stderr)
        return 1
    h, c, dh, dc = generate(db, args.dbc)
    os.makedirs(args.out_dir, exist_ok=True)
    for name, text in (('canmsg.h', h), ('canmsg.c', c), ('canmsg_dispatch.h', dh),
                       ('canmsg_dispatch.c', dc)):
        _write_if_changed(os.path.join(args.out_dir, name), text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
