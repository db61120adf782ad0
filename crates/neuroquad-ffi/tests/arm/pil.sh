#!/usr/bin/env bash
# Processor in the loop: the simulator on the host flies a built-in scenario whose controller runs
# inside QEMU's Cortex-M4F (mps2-an386), on the flight staticlib for thumbv7em-none-eabihf, over the
# guest's semihosting stdin/stdout; the host flies the same controller in lock step and requires
# every command to be bit-identical (pil_host.c, pil_guest.c).
#
#   bash crates/neuroquad-ffi/tests/arm/pil.sh [SIM_STATICLIB] [SCENARIO]
#
# SIM_STATICLIB: the host staticlib with feature `sim` (default target/debug/libneuroquad_ffi.a,
# what `cargo build -p neuroquad-ffi` makes); SCENARIO: a built-in (default circle_wind). Run
# run.sh first: it installs the packages and builds the ARM staticlib this links.
set -euo pipefail
cd "$(dirname "$0")/../../../.."

SIM_LIB="${1:-target/debug/libneuroquad_ffi.a}"
SCENARIO="${2:-circle_wind}"
ARM_LIB=target/arm/thumbv7em-none-eabihf/release/libneuroquad_ffi.a
[ -f "$ARM_LIB" ] || { echo "no $ARM_LIB: run crates/neuroquad-ffi/tests/arm/run.sh first" >&2; exit 1; }
[ -f "$SIM_LIB" ] || cargo build -q -p neuroquad-ffi

SRC=crates/neuroquad-ffi/tests/arm
OUT=target/arm-pil
mkdir -p "$OUT"
CFLAGS="-std=c11 -O2 -Wall -Wextra -Werror -pedantic -ffp-contract=off -Icrates/neuroquad-ffi/include"
ARM_FLAGS="-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16"
${CC:-cc} $CFLAGS -DNQ_FEATURE_SIM "$SRC/pil_host.c" "$SIM_LIB" -lpthread -ldl -lm -o "$OUT/pil-host"
arm-none-eabi-gcc $CFLAGS $ARM_FLAGS --specs=rdimon.specs -T "$SRC/mps2-an386.ld" \
  -Wl,--gc-sections -Wl,--no-warn-rwx-segments "$SRC/pil_guest.c" "$SRC/startup.c" "$ARM_LIB" -lm \
  -o "$OUT/pil.elf" 2> >(grep -v -e 'missing .note.GNU-stack' -e 'NOTE: This behaviour is deprecated' >&2)

start=$(date +%s)
timeout 600 "$OUT/pil-host" "$SCENARIO" qemu-system-arm -machine mps2-an386 -cpu cortex-m4 \
  -nographic -monitor none -serial null -semihosting-config enable=on,target=native \
  -kernel "$OUT/pil.elf"
echo "processor in the loop: $(( $(date +%s) - start )) s"
