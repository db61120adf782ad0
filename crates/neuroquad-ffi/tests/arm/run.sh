#!/usr/bin/env bash
# The flight build of neuroquad-ffi on the Crazyflie's processor, emulated: builds the staticlib
# for thumbv7em-none-eabihf (Cortex-M4F; the single-precision core, on the FPU), links trace.c
# into a bare-metal program for QEMU's mps2-an386 (newlib, semihosting), runs it, and requires
# its results to equal, bit for bit, those of the same program linked with the host's no_std
# staticlib (the same f32 arithmetic). Prints the instructions and the stack each call needs on
# the M4F.
#
#   bash crates/neuroquad-ffi/tests/arm/run.sh [HOST_STATICLIB] [--write-table FILE]
#
# HOST_STATICLIB: the host's no_std build (default target/nostd/debug/libneuroquad_ffi.a, built
# if missing as .ci/run builds it). --write-table writes the measurements as a Markdown table.
# Needs Debian 12's packages below; installs the missing ones with apt-get (as root).
# The ARM build uses Debian's Rust 1.96 (/usr/bin/cargo, /usr/bin/rustc) with its rust-src:
# `-Zbuild-std=core` (RUSTC_BOOTSTRAP=1) builds `core` for the target, whose dependencies cargo
# fetches from crates.io. Its own target dir: target/arm.
set -euo pipefail
cd "$(dirname "$0")/../../../.."

HOST_LIB=target/nostd/debug/libneuroquad_ffi.a
TABLE=
while [ $# -gt 0 ]; do
  case "$1" in
    --write-table) TABLE="${2:?--write-table needs a file}"; shift 2 ;;
    *) HOST_LIB="$1"; shift ;;
  esac
done

PACKAGES="rustc-web cargo-web rust-web-src gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm"
MISSING=
for p in $PACKAGES; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || MISSING="$MISSING $p"
done
if [ -n "$MISSING" ]; then
  echo "installing from Debian:$MISSING"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $MISSING >/dev/null
fi

ARM_TARGET=thumbv7em-none-eabihf
ARM_LIB=target/arm/$ARM_TARGET/release/libneuroquad_ffi.a
# The Crazyflie example's build (examples/crazyflie/src/Kbuild): release, -Os, LTO.
env -u RUSTUP_TOOLCHAIN RUSTC_BOOTSTRAP=1 RUSTC=/usr/bin/rustc RUSTDOC=/usr/bin/rustdoc \
  /usr/bin/cargo build -q --release -p neuroquad-ffi --no-default-features --features panic-handler \
  --target "$ARM_TARGET" -Zbuild-std=core --target-dir target/arm \
  --config 'profile.release.opt-level="s"' --config 'profile.release.lto=true' \
  --config 'profile.release.codegen-units=1' --config 'profile.release.debug=0' 2>&1 |
  { grep -v -e 'dropping unsupported crate type `cdylib`' -e '^$' || true; }
[ -f "$ARM_LIB" ] || { echo "the ARM build did not produce $ARM_LIB" >&2; exit 1; }

if [ ! -f "$HOST_LIB" ]; then
  cargo build -q -p neuroquad-ffi --no-default-features --features panic-handler \
    --target-dir target/nostd --config 'profile.dev.panic="abort"'
fi

SRC=crates/neuroquad-ffi/tests/arm
OUT=target/arm-trace
mkdir -p "$OUT"
CFLAGS="-std=c11 -O2 -Wall -Wextra -Werror -pedantic -ffp-contract=off -Icrates/neuroquad-ffi/include"
ARM_FLAGS="-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16"
${CC:-cc} $CFLAGS "$SRC/trace.c" "$HOST_LIB" -lm -o "$OUT/trace-host"
arm-none-eabi-gcc $CFLAGS $ARM_FLAGS --specs=rdimon.specs -T "$SRC/mps2-an386.ld" \
  -Wl,--gc-sections -Wl,--no-warn-rwx-segments "$SRC/trace.c" "$SRC/startup.c" "$ARM_LIB" -lm \
  -o "$OUT/trace.elf" 2> >(grep -v -e 'missing .note.GNU-stack' -e 'NOTE: This behaviour is deprecated' >&2)

"$OUT/trace-host" > "$OUT/host.txt"
# -icount shift=0: one instruction is one nanosecond of virtual time (trace.c reads it).
timeout 120 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
  -serial null -semihosting-config enable=on,target=native -icount shift=0 \
  -kernel "$OUT/trace.elf" > "$OUT/arm.txt" || {
  echo "QEMU failed or timed out (exit $?); its output:" >&2; cat "$OUT/arm.txt" >&2; exit 1; }
grep -q '^DONE 0 failure' "$OUT/arm.txt" || {
  echo "the ARM run did not finish cleanly:" >&2; grep -v '^[RM] ' "$OUT/arm.txt" >&2; exit 1; }
if ! diff <(grep '^R ' "$OUT/host.txt") <(grep '^R ' "$OUT/arm.txt") > "$OUT/diff.txt"; then
  echo "the Cortex-M4F results differ from the host's (< host, > ARM):" >&2
  cat "$OUT/diff.txt" >&2
  exit 1
fi
# The count is QEMU's: a loop of known length must read as its length (within 1 %).
awk '$1 == "M" && $2 == "calibration" { found = 1; d = $4 - $3; if (d < 0) d = -d
       if (d > $3 / 100) { printf "instruction count off: %d for a loop of %d\n", $4, $3; exit 1 } }
     END { if (!found) { print "no calibration line in the ARM output"; exit 1 } }' "$OUT/arm.txt" >&2
echo "Cortex-M4F (QEMU mps2-an386) and host: $(grep -c '^R ' "$OUT/arm.txt") result lines bit-identical"

# The measurements, as a Markdown table.
{
  echo "| call (thumbv7em-none-eabihf, -Os, LTO) | instructions | stack, B |"
  echo "|---|---:|---:|"
  awk '$1 == "M" && $3 == "init" && $2 != "estimator" && $2 != "horizon" {
         printf "| `%s` init | %d | %d |\n| `%s` step | %d (max %d) | %d |\n| `%s` reset | %d | %d |\n",
                $2, $4, $5, $2, $7, $13, $8, $2, $10, $11 }
       $1 == "M" && $2 == "estimator" {
         printf "| estimator (16 instants) init | %d | %d |\n| estimator propagate (one IMU sample) | %d | %d |\n| estimator position fix | %d | %d |\n| estimator attitude fix | %d | %d |\n",
                $4, $5, $7, $8, $10, $11, $13, $14 }
       $1 == "M" && $2 == "horizon" {
         printf "| horizon filter init | %d | %d |\n| horizon filter propagate (one IMU sample) | %d (max %d) | %d |\n| horizon filter position fix (queued) | %d | %d |\n| horizon filter pose fix (queued) | %d | %d |\n| horizon filter reset | %d | %d |\n",
                $4, $5, $7, $8, $9, $11, $12, $14, $15, $17, $18 }
       $1 == "M" && $2 == "horizon_samples" {
         printf "| horizon filter IMU sample, the horizon still | %d | |\n| horizon filter IMU sample, the horizon consuming a fusion interval (%d of 400) | %d | |\n", $4, $8, $6 }' "$OUT/arm.txt"
  echo
  awk '$1 == "M" && $2 == "controller_size" { printf "Controller context %d B, ", $3 }
       $1 == "M" && $2 == "estimator_size" { printf "estimator context (16 instants) %d B, ", $3 }
       $1 == "M" && $2 == "horizon_size" { printf "horizon filter context %d B on the M4F. ", $3 }' "$OUT/arm.txt"
  awk '$1 == "M" && $2 == "estimator_run" { e = $3 } $1 == "M" && $2 == "horizon_run" { h = $3 }
       END { printf "Over the 0.8 s of the input (500 Hz IMU, a position fix every 20 ms, an attitude fix or\n"
             printf "mocap frame every 100 ms) the estimator runs %.0f instructions a second and the horizon filter\n", e / 0.8
             printf "%.0f (%.2f of it). The horizon filter spends most of it at the samples where the horizon\n", h / 0.8, h / e
             printf "consumes a fusion interval (a covariance propagation and the fixes queued in it: the max);\n"
             printf "a queued fix costs little at its arrival.\n" }' "$OUT/arm.txt"
  arm-none-eabi-size -A "$OUT/trace.elf" | awk '$1 == ".text" { printf "The test program (staticlib, newlib, harness) links to %d B of `.text` (code and read-only data).\n", $2 }'
} > "$OUT/measured.md"
cat "$OUT/measured.md"
if [ -n "$TABLE" ]; then
  {
    echo "<!-- Generated by: bash crates/neuroquad-ffi/tests/arm/run.sh --write-table $TABLE -->"
    echo "# The flight build measured in QEMU's Cortex-M4F"
    echo
    echo "Measured by \`bash crates/neuroquad-ffi/tests/arm/run.sh --write-table $TABLE\`:"
    echo "the inputs of \`crates/neuroquad-ffi/tests/arm/trace.c\` (step: the mean over 200 steps;"
    echo "fixes: the mean over the run; the horizon filter's IMU sample: the mean over the run and"
    echo "the most one sample took), instructions counted by QEMU (\`-icount shift=0\`, read with"
    echo "the SysTick, 40-instruction resolution, checked against a loop of known length), stack"
    echo "painted below the caller's stack pointer (the deepest of all the calls measured)."
    echo "The flight build flies the single-precision core (\`neuroquad-core-f32\`): its arithmetic"
    echo "is the M4F's FPU's (f32), and the host's no_std build of the same arithmetic gives the"
    echo "same bits. With the \`f64\` feature the core is f64 in software, several times slower."
    echo
    cat "$OUT/measured.md"
  } > "$TABLE"
  echo "wrote $TABLE"
fi
