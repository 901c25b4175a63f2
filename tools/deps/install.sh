#!/usr/bin/env bash
# tools/deps/install.sh — install what scara-fc needs on Debian 12 (`make deps` and the deps-*
# steps run it; mk/deps.mk).
#
#   tools/deps/install.sh [--no-venv] [LIST.txt ...]
#
#  1. Debian packages listed in each LIST (one per line, # comments; default
#     tools/deps/debian-packages.txt, what the build and most tests need; debian-vcan.txt is
#     the vcan VM's, debian-report.txt the report's browser test's). The packages of each list
#     are named before anything is installed. Only missing ones are installed; `apt-get update`
#     runs once, only if something is missing. Uses sudo when not root.
#  2. Unless --no-venv: the Python virtualenv .venv/, made with Debian's /usr/bin/python3 (not
#     whatever python3 is first on PATH), with the pinned tools/requirements.txt. Re-installed
#     only when that file changes (its hash is kept in .venv/.requirements.sha256).
#
# Idempotent; when everything is present it checks and exits in well under a second.
# Exit status: 0 when everything is installed, 1 when something failed (named on stderr).
set -u -o pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
WITH_VENV=1
LISTS=()
for a in "$@"; do
    case "$a" in
        --no-venv) WITH_VENV=0 ;;
        -*) printf 'deps: error: unknown option %s (expected --no-venv or package list files)\n' "$a" >&2; exit 1 ;;
        *) LISTS+=("$a") ;;
    esac
done
[ ${#LISTS[@]} -eq 0 ] && LISTS=("$ROOT/tools/deps/debian-packages.txt")
REQS="$ROOT/tools/requirements.txt"
VENV="$ROOT/.venv"
PYTHON=/usr/bin/python3

say() { printf 'deps: %s\n' "$*"; }
err() { printf 'deps: error: %s\n' "$*" >&2; }

# ---- 1. Debian packages --------------------------------------------------------------------
for PKG_LIST in "${LISTS[@]}"; do
    if [ ! -r "$PKG_LIST" ]; then
        err "cannot read the package list $PKG_LIST"
        exit 1
    fi
done
if ! command -v dpkg-query >/dev/null 2>&1 || ! command -v apt-get >/dev/null 2>&1; then
    err "dpkg-query/apt-get not found: this script supports Debian 12 (bookworm) and derivatives"
    exit 1
fi

PKGS=()
for PKG_LIST in "${LISTS[@]}"; do
    mapfile -t L < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$PKG_LIST" | grep -v '^$' | sort -u)
    # the list's first comment line says what it is for
    what="$(sed -n 's/^# *//p' "$PKG_LIST" | head -1)"
    say "${PKG_LIST#"$ROOT"/}, ${what%.}: ${#L[@]} Debian packages: ${L[*]}"
    PKGS+=("${L[@]}")
done
mapfile -t PKGS < <(printf '%s\n' "${PKGS[@]}" | sort -u)

is_installed() {
    [ "$(dpkg-query -W -f='${db:Status-Status}' "$1" 2>/dev/null)" = installed ]
}

MISSING=()
for p in "${PKGS[@]}"; do
    is_installed "$p" || MISSING+=("$p")
done

FAILED=()
if [ ${#MISSING[@]} -eq 0 ]; then
    say "all ${#PKGS[@]} of them are installed"
else
    SUDO=()
    if [ "$(id -u)" -ne 0 ]; then
        if command -v sudo >/dev/null 2>&1; then
            SUDO=(sudo)
        else
            err "not root and sudo is not available; install as root: apt-get install ${MISSING[*]}"
            exit 1
        fi
    fi
    APT=("${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get -y -q
         -o Dpkg::Options::=--force-confdef -o Dpkg::Options::=--force-confold)
    say "installing ${#MISSING[@]} missing Debian package(s): ${MISSING[*]}"
    say "apt-get update"
    if ! "${APT[@]}" update; then
        err "apt-get update failed (network or sources.list?); trying the install anyway"
    fi
    if ! "${APT[@]}" install --no-install-recommends "${MISSING[@]}"; then
        # find out exactly which ones fail, one by one
        err "apt-get install of the whole set failed; retrying package by package"
        for p in "${MISSING[@]}"; do
            is_installed "$p" && continue
            "${APT[@]}" install --no-install-recommends "$p" >/dev/null 2>&1 || true
        done
    fi
    for p in "${MISSING[@]}"; do
        if is_installed "$p"; then
            say "installed $p"
        else
            FAILED+=("$p")
        fi
    done
fi

# ---- 2. Python virtualenv ------------------------------------------------------------------
venv_ok() {
    [ -x "$VENV/bin/python" ] || return 1
    # made by Debian's python3 (a pyenv or other interpreter would not exist on a user's machine)
    grep -qx 'home = /usr/bin' "$VENV/pyvenv.cfg" 2>/dev/null || return 1
    "$VENV/bin/python" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)' \
        2>/dev/null
}

PY_FAILED=0
if [ "$WITH_VENV" -eq 0 ]; then
    :
elif [ ! -x "$PYTHON" ]; then
    err "$PYTHON not found (Debian package python3)"
    PY_FAILED=1
else
    if ! venv_ok; then
        say "creating the Python virtualenv .venv with $PYTHON ($("$PYTHON" --version 2>&1))"
        rm -rf "$VENV"
        if ! "$PYTHON" -m venv "$VENV"; then
            err "'$PYTHON -m venv $VENV' failed (is python3-venv installed?)"
            PY_FAILED=1
        fi
    fi
    if [ "$PY_FAILED" -eq 0 ]; then
        WANT="$(sha256sum "$REQS" | cut -d' ' -f1)"
        HAVE="$(cat "$VENV/.requirements.sha256" 2>/dev/null || true)"
        say "Python: $(grep -c '^[A-Za-z]' "$REQS") pinned packages of tools/requirements.txt in .venv"
        if [ "$WANT" != "$HAVE" ]; then
            say "installing Python packages from tools/requirements.txt into .venv"
            if "$VENV/bin/python" -m pip install --disable-pip-version-check --no-input -q \
                -r "$REQS"; then
                echo "$WANT" >"$VENV/.requirements.sha256"
                say "Python packages installed: $(grep -c '^[A-Za-z]' "$REQS") pinned"
            else
                err "pip install -r tools/requirements.txt failed (see pip's message above)"
                PY_FAILED=1
            fi
        else
            say "Python virtualenv .venv is up to date with tools/requirements.txt"
        fi
    fi
fi

# ---- summary -------------------------------------------------------------------------------
if [ ${#FAILED[@]} -ne 0 ] || [ "$PY_FAILED" -ne 0 ]; then
    [ ${#FAILED[@]} -ne 0 ] && err "these Debian packages could not be installed: ${FAILED[*]}"
    [ "$PY_FAILED" -ne 0 ] && err "the Python virtualenv .venv is not complete"
    exit 1
fi
say "ok"
