#!/usr/bin/env bash
# Where the estimator's instructions go on the Cortex-M4F: links profile.c with the flight
# staticlib that run.sh builds (target/arm), runs it in QEMU's mps2-an386 logging every block
# it executes, and prints the instructions per function of ten IMU samples and of one delayed
# position fix (profile.py). Run run.sh first; the log (about 30 MB) is deleted after.
#
#   bash crates/neuroquad-ffi/tests/arm/profile.sh
set -euo pipefail
cd "$(dirname "$0")/../../../.."
SRC=crates/neuroquad-ffi/tests/arm
LIB=target/arm/thumbv7em-none-eabihf/release/libneuroquad_ffi.a
[ -f "$LIB" ] || { echo "no $LIB: run $SRC/run.sh first" >&2; exit 1; }
OUT=target/arm-trace
mkdir -p "$OUT"
arm-none-eabi-gcc -std=c11 -O2 -Wall -Wextra -Werror -ffp-contract=off \
  -Icrates/neuroquad-ffi/include -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
  --specs=rdimon.specs -T "$SRC/mps2-an386.ld" -Wl,--gc-sections -Wl,--no-warn-rwx-segments \
  "$SRC/profile.c" "$SRC/startup.c" "$LIB" -lm -o "$OUT/profile.elf" \
  2> >(grep -v -e 'missing .note.GNU-stack' -e 'NOTE: This behaviour is deprecated' >&2)
LOG="$OUT/profile.log"
trap 'rm -f "$LOG"' EXIT
timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
  -serial null -semihosting-config enable=on,target=native -icount shift=0 \
  -d in_asm,exec,nochain -D "$LOG" -kernel "$OUT/profile.elf" > /dev/null
# Symbols demangled by c++filt (binutils reads Rust's v0 mangling), crate hashes dropped.
python3 "$SRC/profile.py" "$LOG" | c++filt | sed -E 's/\[[0-9a-f]{16}\]//g' | cut -c1-160
