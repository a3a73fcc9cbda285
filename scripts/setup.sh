#!/usr/bin/env bash
# Set up everything the README's two commands need, on a fresh machine of this kind:
#   scripts/setup.sh runtime   → .venv with quadcatch (runtime dependencies)
#   scripts/setup.sh dev       → .venv with quadcatch[dev,train] (tests, pyrealsense2, training)
# Every package comes at the version pinned in constraints/lock.txt (`make lock` writes it), so
# that the runtime and the dev set are the same on every machine; pip, setuptools and wheel too
# (the project is built without build isolation, with the pinned setuptools).
# Idempotent: a stamp keyed on pyproject.toml and the lock file skips work that is already done.
set -euo pipefail
cd "$(dirname "$0")/.."
what="${1:-runtime}"
PYTHON="${PYTHON:-python3.11}"
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3
VENV="${VENV:-.venv}"

# System library: pyrealsense2 needs libusb-1.0 (Debian: libusb-1.0-0).
if [ "$what" = dev ] && ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then
  # `env` makes the variable an argument: after "$SUDO" expands to nothing (as root), a bare
  # VAR=value word would be taken as the command's name.
  SUDO=(); [ "$(id -u)" -ne 0 ] && SUDO=(sudo)
  echo "setup: installing libusb-1.0-0 (needed by pyrealsense2)" >&2
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq >&2 \
    && "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0 >&2 \
    || { echo "setup: could not install libusb-1.0-0; install it with: sudo apt-get install libusb-1.0-0" >&2; exit 2; }
fi

LOCK=constraints/lock.txt
[ -f "$LOCK" ] || { echo "setup: $LOCK is missing; write it with: make lock" >&2; exit 2; }
hash=$(cat pyproject.toml "$LOCK" | sha1sum | cut -c1-12)
stamp="$VENV/.stamp-$what-$hash"
[ -f "$stamp" ] && exit 0

# Disk: the training extra brings torch's CUDA build (the only torchvision-compatible torch on
# this machine kind's disk), about 7 GB in the venv; the runtime about 1.5 GB. Say so up front
# rather than fail half-way with pip's "No space left on device".
case "$what" in dev) need_mb=7500 ;; *) need_mb=1500 ;; esac
mkdir -p "$VENV"
have_mb=$(df -Pm "$VENV" | awk 'NR==2 {print $4}')
used_mb=$(du -sm "$VENV" 2>/dev/null | cut -f1)
if [ -n "$have_mb" ] && [ $((have_mb + ${used_mb:-0})) -lt "$need_mb" ]; then
  echo "setup: $VENV needs about $need_mb MB for quadcatch's '$what' install, but its disk has" \
       "only $have_mb MB free (and $VENV holds ${used_mb:-0} MB); free some space, or point" \
       "VENV= at a larger disk, e.g. VENV=/mnt/big/qc-venv make test" >&2
  exit 2
fi
[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
# This machine kind's pip.conf names local indexes that may be absent: hide only that warning.
quiet() { "$@" 2>&1 | { grep -v "is ignored: it is neither a file nor a directory" || true; } >&2; }
quiet "$VENV/bin/python" -m pip install -q -c "$LOCK" pip setuptools wheel
case "$what" in
  runtime) extras="" ;;
  dev) extras="[dev,train]" ;;
  *) echo "setup: unknown target $what (runtime|dev)" >&2; exit 2 ;;
esac
echo "setup: installing quadcatch$extras into $VENV (first run only)" >&2
quiet "$VENV/bin/python" -m pip install -q -c "$LOCK" --no-build-isolation -e ".$extras"
rm -f "$VENV"/.stamp-"$what"-*
touch "$stamp"
