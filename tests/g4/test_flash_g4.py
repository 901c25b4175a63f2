#!/usr/bin/env python3
"""test_flash_g4.py — `make flash` without hardware: tools/cross/flash_g4.py builds openocd's
command line (ST-Link interface, STM32G4 target, program + verify + reset), refuses a missing
image or a non-ARM file, names a missing openocd or configuration file (exit 2), and with
--dry-run never runs openocd."""
import os
import subprocess
import sys
import tempfile

TOOL = os.path.join(os.path.dirname(__file__), "..", "..", "tools", "cross", "flash_g4.py")


def run(*args, env=None):
    p = subprocess.run([sys.executable, TOOL, *args], capture_output=True, text=True, env=env)
    return p.returncode, p.stdout + p.stderr


def main():
    fails = []
    with tempfile.TemporaryDirectory() as d:
        elf = os.path.join(d, "fw.elf")
        with open(elf, "wb") as f:  # a minimal 32-bit little-endian ARM ELF header
            f.write(b"\x7fELF\x01\x01\x01" + bytes(11) + b"\x28\x00" + bytes(32))
        scripts = os.path.join(d, "scripts")
        for c in ("interface/stlink.cfg", "target/stm32g4x.cfg"):
            os.makedirs(os.path.dirname(os.path.join(scripts, c)), exist_ok=True)
            open(os.path.join(scripts, c), "w").close()
        fake = os.path.join(d, "openocd")  # a stand-in that must never run in a dry run
        with open(fake, "w") as f:
            f.write("#!/bin/sh\ntouch " + os.path.join(d, "RAN") + "\n")
        os.chmod(fake, 0o755)
        rc, out = run("--elf", elf, "--openocd", fake, "--scripts", scripts, "--dry-run")
        want = (f"-f interface/stlink.cfg -f target/stm32g4x.cfg -c 'program {elf} verify "
                "reset exit'")
        if rc != 0 or want not in out or os.path.exists(os.path.join(d, "RAN")):
            fails.append(f"dry run: rc {rc}, command line or no-run wrong:\n{out}")
        rc, out = run("--elf", elf, "--openocd", "no-such-openocd-g4", "--scripts", scripts)
        if rc != 2 or "no-such-openocd-g4: not found on PATH" not in out:
            fails.append(f"missing openocd: rc {rc}\n{out}")
        os.remove(os.path.join(scripts, "target/stm32g4x.cfg"))
        rc, out = run("--elf", elf, "--openocd", fake, "--scripts", scripts, "--dry-run")
        if rc != 2 or "target/stm32g4x.cfg: missing" not in out:
            fails.append(f"missing cfg: rc {rc}\n{out}")
        with open(elf, "wb") as f:
            f.write(b"not an elf")
        rc, out = run("--elf", elf, "--openocd", fake, "--scripts", scripts)
        if rc != 2 or "not a 32-bit ARM ELF" not in out or os.path.exists(os.path.join(d, "RAN")):
            fails.append(f"bad image: rc {rc}\n{out}")
        rc, out = run("--elf", os.path.join(d, "none.elf"), "--dry-run")
        if rc != 2 or "no such file" not in out:
            fails.append(f"missing image: rc {rc}\n{out}")
    for f in fails:
        print("FAIL " + f)
    print(f"test_flash_g4: {5 - len(fails)}/5 passed")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
