"""The generated C codec ($(BUILD)/gen/bus/canmsg.[ch]) against cantools' reading of hil/bus/scara.dbc.

Encode with cantools, decode with C and vice versa, over random values and the range edges of
every signal of every message; random frames decoded by both; the E2E CRC against crccheck's
Crc8SaeJ1850; the generated message table against the DBC.  The C side runs in
$(BUILD)/host/hil/codec_helper (a line protocol on stdin/stdout).
"""
import math
import random
import subprocess

import cantools
from crccheck.crc import Crc8SaeJ1850

import busenv

RANDOM_ROUNDS = 300
SEED = 20261213


class Helper:
    def __init__(self):
        self.p = subprocess.Popen([busenv.CODEC_HELPER], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True, bufsize=1)

    def ask(self, line):
        self.p.stdin.write(line + '\n')
        self.p.stdin.flush()
        return self.p.stdout.readline().split()

    def table(self):
        self.p.stdin.write('T\n')
        self.p.stdin.flush()
        msgs = []
        while True:
            f = self.p.stdout.readline().split()
            if f[0] == 'END':
                return msgs
            if f[0] == 'M':
                msgs.append({'idx': int(f[1]), 'id': int(f[2]), 'name': f[3], 'len': int(f[4]),
                             'fd': f[5] == '1', 'cycle': int(f[6]), 'delay': int(f[7]),
                             'data_id': int(f[8]), 'max_delta': int(f[9]), 'signals': []})
            else:
                msgs[-1]['signals'].append({'name': f[1], 'start': int(f[2]), 'length': int(f[3]),
                                            'signed': f[4] == '1', 'min': int(f[5]),
                                            'max': int(f[6])})

    def close(self):
        self.p.stdin.close()
        self.p.wait(timeout=10)


def db():
    return cantools.database.load_file(busenv.DBC, strict=True)


def raw_range(sig):
    """Accepted raw range from cantools' scaled min/max, clipped to the bit width."""
    lo_b = -(1 << (sig.length - 1)) if sig.is_signed else 0
    hi_b = (1 << (sig.length - 1)) - 1 if sig.is_signed else (1 << sig.length) - 1
    a = (sig.minimum - sig.offset) / sig.scale
    b = (sig.maximum - sig.offset) / sig.scale
    a, b = min(a, b), max(a, b)
    return max(lo_b, math.ceil(a - 1e-6)), min(hi_b, math.floor(b + 1e-6))


def valid_raws(sig):
    if sig.choices:
        return sorted(int(k) for k in sig.choices)
    return None


def random_raw(rng, sig):
    v = valid_raws(sig)
    if v:
        return rng.choice(v)
    lo, hi = raw_range(sig)
    return rng.choice([lo, hi, rng.randint(lo, hi), rng.randint(lo, hi)])


def e2e_crc(msg, frame):
    did = msg.dbc.attributes['E2E_DataID'].value
    return Crc8SaeJ1850.calc(bytes([did & 0xFF, did >> 8]) + bytes(frame[1:]))


def test_table_matches_dbc():
    d = db()
    h = Helper()
    try:
        table = h.table()
    finally:
        h.close()
    assert len(table) == len(d.messages)
    for t, m in zip(table, d.messages):
        assert (t['id'], t['name'], t['len'], t['fd']) == (m.frame_id, m.name, m.length, m.is_fd)
        assert t['cycle'] == (m.cycle_time or 0), m.name
        delay = m.dbc.attributes.get('GenMsgDelayTime')
        assert t['delay'] == (delay.value if delay else 0), m.name
        assert t['data_id'] == m.dbc.attributes['E2E_DataID'].value
        assert [s['name'] for s in t['signals']] == [s.name for s in m.signals]
        for ts, s in zip(t['signals'], m.signals):
            assert (ts['start'], ts['length'], ts['signed']) == (s.start, s.length, s.is_signed)
            v = valid_raws(s)
            want = (min(v), max(v)) if v else raw_range(s)
            assert (ts['min'], ts['max']) == want, f'{m.name}.{s.name}'


def test_cantools_encode_c_decode():
    d = db()
    rng = random.Random(SEED)
    h = Helper()
    try:
        for idx, m in enumerate(d.messages):
            for _ in range(RANDOM_ROUNDS):
                raw = {s.name: random_raw(rng, s) for s in m.signals}
                phys = {s.name: raw[s.name] * s.scale + s.offset for s in m.signals}
                for s in m.signals:
                    if s.choices:
                        phys[s.name] = raw[s.name]
                data = m.encode(phys, scaling=True, strict=True)
                r = h.ask(f'U {idx} {data.hex()}')
                assert r[0] == 'OK', (m.name, raw, r)
                got = [int(x) for x in r[1:]]
                assert got == [raw[s.name] for s in m.signals], (m.name, raw, got)
    finally:
        h.close()


def test_c_encode_cantools_decode():
    d = db()
    rng = random.Random(SEED + 1)
    h = Helper()
    try:
        for idx, m in enumerate(d.messages):
            for _ in range(RANDOM_ROUNDS):
                raw = [random_raw(rng, s) for s in m.signals]
                r = h.ask(f'P {idx} ' + ' '.join(map(str, raw)))
                assert r[0] == 'OK', (m.name, raw, r)
                frame = bytes.fromhex(r[1])
                dec = m.decode(frame, scaling=False, decode_choices=False)
                assert [dec[s.name] for s in m.signals] == raw, m.name
                phys = m.decode(frame, scaling=True, decode_choices=False)
                for s, v in zip(m.signals, raw):
                    assert abs(phys[s.name] - (v * s.scale + s.offset)) <= 1e-9 * max(1, abs(v)), s.name
                # with E2E: the CRC byte is crccheck's J1850 over data id + payload; the
                # CANopen frames (E2E_DataID 0: NMT, SYNC, heartbeats) have none, encode = pack
                r = h.ask(f'E {idx} ' + ' '.join(map(str, raw)))
                assert r[0] == 'OK'
                e = bytes.fromhex(r[1])
                if m.dbc.attributes['E2E_DataID'].value == 0:
                    assert e == frame and not {'CRC', 'Alive'} & {s.name for s in m.signals}, m.name
                    continue
                assert e[1:] == frame[1:]
                assert e[0] == e2e_crc(m, e), m.name
                assert h.ask(f'C {idx} {e.hex()}') == ['OK', 'initial']
                bad = bytearray(e)
                bad[rng.randrange(len(bad))] ^= 1 << rng.randrange(8)
                assert h.ask(f'C {idx} {bytes(bad).hex()}') == ['OK', 'bad-crc']
    finally:
        h.close()


def test_out_of_range_refused_by_both():
    d = db()
    h = Helper()
    checked = 0
    try:
        for idx, m in enumerate(d.messages):
            base = [random_raw(random.Random(idx), s) for s in m.signals]
            for j, s in enumerate(m.signals):
                lo_b = -(1 << (s.length - 1)) if s.is_signed else 0
                hi_b = (1 << (s.length - 1)) - 1 if s.is_signed else (1 << s.length) - 1
                lo, hi = raw_range(s)
                v = valid_raws(s)
                bad = []
                if v:
                    bad = [x for x in range(lo_b, hi_b + 1) if x not in v][:3]
                else:
                    bad = [x for x in (lo - 1, hi + 1) if lo_b <= x <= hi_b]
                for b in bad:
                    raw = list(base)
                    raw[j] = b
                    r = h.ask(f'P {idx} ' + ' '.join(map(str, raw)))
                    assert r == ['ERR', '-2'], (m.name, s.name, b, r)
                    if not v:  # cantools checks scaled ranges (not value tables) when strict
                        phys = {x.name: rv * x.scale + x.offset for x, rv in zip(m.signals, raw)}
                        try:
                            m.encode(phys, scaling=True, strict=True)
                            raise AssertionError(f'cantools accepted {m.name}.{s.name} = {b}')
                        except cantools.database.EncodeError:
                            pass
                    checked += 1
    finally:
        h.close()
    assert checked >= 15, checked  # the DBC has enough restricted signals for this to mean something


def test_random_frames_decoded_alike():
    d = db()
    rng = random.Random(SEED + 2)
    h = Helper()
    accepted = refused = 0
    try:
        for idx, m in enumerate(d.messages):
            for _ in range(RANDOM_ROUNDS):
                frame = bytes(rng.randrange(256) for _ in range(m.length))
                dec = m.decode(frame, scaling=False, decode_choices=False)
                ok = True
                for s in m.signals:
                    v = valid_raws(s)
                    lo, hi = raw_range(s)
                    if (v and dec[s.name] not in v) or not lo <= dec[s.name] <= hi:
                        ok = False
                r = h.ask(f'U {idx} {frame.hex()}')
                if ok:
                    assert r[0] == 'OK' and [int(x) for x in r[1:]] == [dec[s.name] for s in m.signals]
                    accepted += 1
                else:
                    assert r == ['ERR', '-2'], (m.name, frame.hex(), r)
                    refused += 1
            # wrong lengths are refused
            assert h.ask(f'U {idx} {bytes(m.length + 1).hex()}') == ['ERR', '-1']
    finally:
        h.close()
    assert accepted > 100 and refused > 100
