"""Instructions per function from QEMU's `-d in_asm,exec,nochain` log (profile.sh).

Each translated block's instructions are read from its `IN:` listing; every `Trace` line is one
execution of a block, named by its symbol. Between an execution of `marker_begin` and one of
`marker_end` the executions are summed per symbol, one table per window.
"""
import collections
import re
import sys

TRACE = re.compile(r"^Trace \d+: (0x[0-9a-f]+) \[[0-9a-f/]+\] ?(\S*)")


def main(path, top=25):
    blocks, listing = {}, None
    windows, inside = [], False
    for line in open(path, errors="replace"):
        if line.startswith("IN:"):
            listing = 0
            continue
        if listing is not None and line.startswith("0x"):
            listing += 1
            continue
        m = TRACE.match(line)
        if not m:
            continue
        host, sym = m.groups()
        if listing is not None:
            blocks[host], listing = listing, None
        if sym == "marker_begin":
            if not inside:
                windows.append(collections.Counter())
            inside = True
        elif sym == "marker_end":
            inside = False
        elif inside:
            windows[-1][sym] += blocks.get(host, 0)
    for w, counts in enumerate(windows):
        total = sum(counts.values())
        print(f"window {w}: {total} instructions")
        for sym, n in counts.most_common(top):
            print(f"  {n:8d} {100 * n / total:5.1f} %  {sym}")


if __name__ == "__main__":
    main(sys.argv[1])
