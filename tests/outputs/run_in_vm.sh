#!/bin/sh
# Run the uinput output tests (tests/outputs/test_uinput.py) in a real Linux kernel: a small qemu VM
# with Debian's kernel, which loads uinput and evdev, mounts this machine's / read-only and runs
# pytest there as root. See ../shared/TESTING.md ("Virtual gamepad").
#
#   sh tests/outputs/run_in_vm.sh [extra pytest arguments]
#
# Needs: apt-get install -y --no-install-recommends qemu-system-x86 busybox-static cpio, and the
# project's .venv (pip install -e '.[test]'). The VM is built once (about 11 s) into
# $BODYPAD_VM_DIR (default ~/.cache/bodypad/uinput-vm) by $BODYPAD_VM_BUILD (default
# ../shared/tools/uinput-vm/build_vm.sh beside the checkout). Exits with pytest's status.
set -eu
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
VM_DIR=${BODYPAD_VM_DIR:-${XDG_CACHE_HOME:-${HOME:-/tmp}/.cache}/bodypad/uinput-vm}
BUILD=${BODYPAD_VM_BUILD:-$ROOT/../shared/tools/uinput-vm/build_vm.sh}
for tool in qemu-system-x86_64 busybox cpio; do
    command -v "$tool" >/dev/null 2>&1 || {
        echo "run_in_vm.sh: $tool is missing: apt-get install -y --no-install-recommends qemu-system-x86 busybox-static cpio" >&2
        exit 2
    }
done
[ -x "$ROOT/.venv/bin/python" ] || { echo "run_in_vm.sh: no $ROOT/.venv: python3 -m venv .venv && .venv/bin/pip install -e '.[test]'" >&2; exit 2; }
if [ ! -x "$VM_DIR/vm.sh" ] || [ ! -f "$VM_DIR/vmlinuz" ] || [ ! -f "$VM_DIR/initramfs.cpio.gz" ]; then
    [ -f "$BUILD" ] || { echo "run_in_vm.sh: VM builder not found at $BUILD (set BODYPAD_VM_BUILD)" >&2; exit 2; }
    # the builder asks apt which kernel package linux-image-amd64 points at: it needs package lists
    if ! apt-cache depends linux-image-amd64 2>/dev/null | grep -q "Depends: linux-image-"; then
        if [ "$(id -u)" = 0 ]; then
            apt-get update -qq
        else
            echo "run_in_vm.sh: apt has no package lists: run sudo apt-get update first" >&2
            exit 2
        fi
    fi
    mkdir -p "$VM_DIR"
    sh "$BUILD" "$VM_DIR"
fi
# The expected events of the flight-profile test: the same run through the record backend, here on
# the host (seconds here, minutes under emulation); the guest reads the file through its view of /.
EXPECTED=$(mktemp "${TMPDIR:-/tmp}/bodypad-flight-expected.XXXXXX")
trap 'rm -f "$EXPECTED"' EXIT
(cd "$ROOT" && .venv/bin/python -m tests.support.flight_run "$EXPECTED")
# The guest runs with a clean environment, / read-only and TMPDIR=/run (a tmpfs).
start=$(date +%s)
status=0
"$VM_DIR/vm.sh" "cd '$ROOT' && BODYPAD_REQUIRE_UINPUT=1 BODYPAD_FLIGHT_EXPECTED='$EXPECTED' .venv/bin/python -m pytest -p no:cacheprovider -p no:hypothesispytest --color=no -q -rs tests/outputs/test_uinput.py $*" || status=$?
echo "run_in_vm.sh: VM run took $(( $(date +%s) - start )) s (boot, tests, power-off)"
exit $status
