#!/usr/bin/env bash
# Processor in the loop: the simulator on the host flies a built-in scenario whose controller runs
# inside QEMU's Cortex-M4F (mps2-an386), on the flight staticlib for thumbv7em-none-eabihf (the
# single-precision core), over the guest's semihosting stdin/stdout; the same guest program built
# for the host against the host's flight staticlib (the same f32 arithmetic) flies in lock step,
# and every command must be bit-identical (pil_host.c, pil_guest.c); and the trajectory must be
# bit-identical to the simulator's own flight of the scenario with its single-precision
# controller (`neuroquad run SCENARIO --set controller.precision='"f32"'`).
#
#   bash crates/neuroquad-ffi/tests/arm/pil.sh [SIM_STATICLIB] [SCENARIO] [HOST_FLIGHT_STATICLIB]
#
# SIM_STATICLIB: the host staticlib with feature `sim` (default target/debug/libneuroquad_ffi.a,
# what `cargo build -p neuroquad-ffi` makes); SCENARIO: a built-in (default circle_wind);
# HOST_FLIGHT_STATICLIB: the host's no_std build (default target/nostd/debug/libneuroquad_ffi.a,
# what run.sh and .ci/run build). The CLI is $NQ_CLI (default target/debug/neuroquad, built if
# missing). Run run.sh first: it installs the packages and builds the ARM
# staticlib this links.
set -euo pipefail
cd "$(dirname "$0")/../../../.."

SIM_LIB="${1:-target/debug/libneuroquad_ffi.a}"
SCENARIO="${2:-circle_wind}"
HOST_FLIGHT_LIB="${3:-target/nostd/debug/libneuroquad_ffi.a}"
NQ_CLI="${NQ_CLI:-target/debug/neuroquad}"
ARM_LIB=target/arm/thumbv7em-none-eabihf/release/libneuroquad_ffi.a
[ -f "$ARM_LIB" ] || { echo "no $ARM_LIB: run crates/neuroquad-ffi/tests/arm/run.sh first" >&2; exit 1; }
[ -f "$SIM_LIB" ] || cargo build -q -p neuroquad-ffi
[ -x "$NQ_CLI" ] || cargo build -q -p neuroquad
[ -f "$HOST_FLIGHT_LIB" ] || { echo "no $HOST_FLIGHT_LIB: run crates/neuroquad-ffi/tests/arm/run.sh first" >&2; exit 1; }

SRC=crates/neuroquad-ffi/tests/arm
OUT=target/arm-pil
mkdir -p "$OUT"
CFLAGS="-std=c11 -O2 -Wall -Wextra -Werror -pedantic -ffp-contract=off -Icrates/neuroquad-ffi/include"
ARM_FLAGS="-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16"
${CC:-cc} $CFLAGS -DNQ_FEATURE_SIM "$SRC/pil_host.c" "$SIM_LIB" -lpthread -ldl -lm -o "$OUT/pil-host"
${CC:-cc} $CFLAGS "$SRC/pil_guest.c" "$HOST_FLIGHT_LIB" -lm -o "$OUT/pil-guest-host"
arm-none-eabi-gcc $CFLAGS $ARM_FLAGS --specs=rdimon.specs -T "$SRC/mps2-an386.ld" \
  -Wl,--gc-sections -Wl,--no-warn-rwx-segments "$SRC/pil_guest.c" "$SRC/startup.c" "$ARM_LIB" -lm \
  -o "$OUT/pil.elf" 2> >(grep -v -e 'missing .note.GNU-stack' -e 'NOTE: This behaviour is deprecated' >&2)

# The simulator's own flight with the f32 controller: the trajectory the processor must fly.
rm -rf "$OUT/sim-f32"
"$NQ_CLI" run "$SCENARIO" --no-figures --set 'controller.precision="f32"' --out "$OUT/sim-f32" >/dev/null

start=$(date +%s)
timeout 600 "$OUT/pil-host" "$SCENARIO" "$OUT/pil-guest-host" "$OUT/sim-f32/$SCENARIO/timeseries.csv" qemu-system-arm -machine mps2-an386 -cpu cortex-m4 \
  -nographic -monitor none -serial null -semihosting-config enable=on,target=native \
  -kernel "$OUT/pil.elf"
echo "processor in the loop: $(( $(date +%s) - start )) s"
