"""Peak memory of the CLI against the length of the run: it does not grow with the steps.

    python python/bench/memory.py [--cli target/release/neuroquad] [--steps 100000 1000000] [--page FILE]

Flies ``neuroquad run circle_wind`` (``se3``, 20 ms a step) for each number of steps, without
and with figures, each as a process of its own, and prints the process's peak resident set
(``ru_maxrss`` from ``wait4`` on its pid: the child's own, not every child's) and the size of
the CSV it streamed. The peak stays flat in the number of steps: the CSV streams to disk, the
figure copy is bounded and the reference is generated as the run goes; the figures add a fixed
amount. ``crates/neuroquad-cli/tests/memory.rs`` asserts the same on two short runs.
``--page FILE`` also writes the table, stamped with the machine, the load, the date and the
commit, into the ``<!-- measure:memory -->`` block of FILE (``docs/src/results/speed.md``).
Needs only the Python standard library and the binary (Linux or macOS: ``os.wait4``).
"""

import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import page  # noqa: E402

TS_S = 0.02  # circle_wind's control period
# ru_maxrss is in kilobytes on Linux and in bytes on macOS.
RSS_UNIT = 1 if sys.platform == "darwin" else 1024


def peak(cli, out, steps, figures):
    """Peak RSS in bytes of one run of `steps` steps into `out`, and its CSV's size."""
    cmd = [str(cli), "run", "circle_wind", "--controller", "se3", "--out", str(out),
           "--set", f"duration_s={steps * TS_S:g}", "--set", "settle_s=0"]
    if not figures:
        cmd.append("--no-figures")
    child = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        print(f"{' '.join(cmd)}: exit {child.returncode}", file=sys.stderr)
        sys.exit(1)
    csv = out / "circle_wind" / "timeseries.csv"
    return usage.ru_maxrss * RSS_UNIT, csv.stat().st_size


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", help="the neuroquad binary (default: target/release, else target/debug)")
    ap.add_argument("--steps", type=int, nargs="+", default=[100_000, 1_000_000], help="run lengths, steps")
    ap.add_argument("--page", metavar="FILE", help="also write the table into FILE's measure:memory block")
    args = ap.parse_args()
    if any(n < 1 for n in args.steps):
        print("--steps: every length must be at least 1", file=sys.stderr)
        sys.exit(2)
    if args.page:
        page.check_block(args.page, "memory")
    cli = page.find_cli(args.cli)
    if cli is None:
        print("--cli: no neuroquad binary under target/ (cargo build --release -p neuroquad)", file=sys.stderr)
        sys.exit(2)
    load = os.getloadavg()
    rows = []
    print(f"{'steps':>10} {'figures':>8} {'peak RSS, MB':>13} {'CSV, MB':>9}")
    with tempfile.TemporaryDirectory(prefix="neuroquad-memory-") as d:
        for steps in args.steps:
            for figures in (False, True):
                out = pathlib.Path(d) / f"{steps}-{int(figures)}"
                rss, csv = peak(cli, out, steps, figures)
                # The run's files are not kept: a long run's CSV is hundreds of MB.
                shutil.rmtree(out)
                print(f"{steps:>10,} {'yes' if figures else 'no':>8} {rss / 1e6:>13.1f} {csv / 1e6:>9.0f}")
                rows.append(f"| {steps:,} | {'yes' if figures else 'no'} | {rss / 1e6:.1f} | {csv / 1e6:,.0f} |")
    if args.page:
        flags = f" --cli {args.cli}" if args.cli else ""
        if args.steps != [100_000, 1_000_000]:
            flags += " --steps " + " ".join(str(n) for n in args.steps)
        version = subprocess.run([str(cli), "--version"], capture_output=True, text=True).stdout.strip()
        shown = os.path.relpath(cli.resolve(), page.REPO)
        body = ("`neuroquad run circle_wind --controller se3` for each length, a process each; peak "
                "resident set of the process (`ru_maxrss`) and the size of the CSV it streamed.\n\n"
                "| steps | figures | peak RSS, MB | `timeseries.csv`, MB |\n| ---: | --- | ---: | ---: |\n"
                + "\n".join(rows))
        page.write_block(args.page, "memory", f"python python/bench/memory.py{flags} --page {args.page}",
                         load, body, measured=f"the binary `{shown}` ({version or 'no --version'})")


if __name__ == "__main__":
    main()
