"""kvfile — the project's one Python reader of `key = value` text files.

The firmware parameter files (docs/parameters.md), the plant configs (sim/models/plant.cfg),
the workpiece files (sim/models/workpieces/*.wp), firmware/params/arm.cfg and the gain sets of
tools/gaincheck.py share one format, read here (the C++ plant's reader is sim/kvfile.cc, the
firmware's is firmware/port/posix/params_file.c):

  one `key = value` per line; '#' starts a comment; blank lines are skipped; key and value are
  stripped of blanks.

    for kv in kvfile.read(path, MyError):          # kv.key, kv.value, kv.line, kv.where
        ...
    kvfile.as_dict(path, MyError)                  # {key: value text}

Errors are raised as the caller's exception class (default KvError), naming the file and the
line: "<path>: cannot read[ <what>]: <reason>", "<path>:<n>: '<text>': expected 'key = value'"
and, with twice=False, "<path>:<n>: key '<k>' given twice (first on line <m>, again on line <n>)".
error=OSError lets the open's own OSError through. lenient=True skips lines without '=' instead (readers that pick a few keys out of a file another
program checks). Standard library only (the build-time generators use it).
"""
from __future__ import annotations

import dataclasses


class KvError(ValueError):
    pass


@dataclasses.dataclass(frozen=True)
class KvLine:
    key: str
    value: str
    line: int
    where: str  # "<path>:<line>", for the caller's messages about the value


def parse(text: str, path: str, error=KvError, *, lenient: bool = False, twice: bool = True) -> list[KvLine]:
    """The key = value lines of text (read from path: the messages name it)."""
    out, first = [], {}
    for n, raw in enumerate(text.splitlines(), 1):
        s = raw.split("#", 1)[0].strip()
        if not s:
            continue
        where = f"{path}:{n}"
        if "=" not in s:
            if lenient:
                continue
            raise error(f"{where}: '{s}': expected 'key = value'")
        k, v = (t.strip() for t in s.split("=", 1))
        if not twice and k in first:
            raise error(f"{where}: key '{k}' given twice (first on line {first[k]}, again on line {n})")
        first.setdefault(k, n)
        out.append(KvLine(k, v, n, where))
    return out


def read(path: str, error=KvError, *, what: str = "", lenient: bool = False, twice: bool = True) -> list[KvLine]:
    """The key = value lines of the file at path (see the module's doc for the errors)."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        if issubclass(OSError, error):  # the caller handles the open's own OSError
            raise
        raise error(f"{path}: cannot read{' ' + what if what else ''}: {e.strerror}") from None
    return parse(text, path, error, lenient=lenient, twice=twice)


def as_dict(path: str, error=KvError, **kw) -> dict[str, str]:
    """{key: value text} of the file (a key given twice: the last one, unless twice=False)."""
    return {kv.key: kv.value for kv in read(path, error, **kw)}
