#!/usr/bin/env python3
"""Checks the book (docs/src) the way a reader would meet it.

- every relative link and image target exists, and every `#anchor` names a heading of the
  page it points to (mdBook's id rules);
- every page is listed in SUMMARY.md, and SUMMARY.md lists only pages that exist;
- with a `neuroquad` binary as the first argument, every `neuroquad <command>` in a shell code
  block names a command of `neuroquad --help`.

Exit 1 with one line per problem. Usage: .ci/book-check.py [path/to/neuroquad]
"""
import os
import re
import subprocess
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "src"))
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^(```+|~~~+)(.*)$")


def slug(heading):
    heading = re.sub(r"<[^>]*>", "", heading)
    heading = re.sub(r"[`*]", "", heading)
    heading = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)
    out = []
    for ch in heading.strip().lower():
        if ch.isalnum() or ch in "_-":
            out.append(ch)
        elif ch.isspace():
            out.append("-")
    return "".join(out)


def split_blocks(text):
    """Yields (line, in_code, fence_info) for every line."""
    fence = None
    info = ""
    for line in text.split("\n"):
        m = FENCE.match(line.strip())
        if m and (fence is None or m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence)):
            if fence is None:
                fence, info = m.group(1), m.group(2).strip()
            else:
                fence, info = None, ""
            yield line, True, info
            continue
        yield line, fence is not None, info


def anchors(path):
    ids = set()
    seen = {}
    with open(path, encoding="utf-8") as f:
        for line, code, _ in split_blocks(f.read()):
            if code:
                continue
            m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if m:
                base = slug(m.group(2))
                n = seen.get(base, 0)
                ids.add(base if n == 0 else f"{base}-{n}")
                seen[base] = n + 1
    return ids


def main():
    problems = []
    pages = []
    for dirpath, _, files in os.walk(ROOT):
        pages += [os.path.join(dirpath, f) for f in files if f.endswith(".md")]
    cache = {}
    commands = None
    if len(sys.argv) > 1:
        out = subprocess.run([sys.argv[1], "--help"], capture_output=True, text=True, check=True)
        section = out.stdout.split("Commands:")[1].split("Options:")[0]
        commands = {l.split()[0] for l in section.splitlines() if l.strip() and l.startswith("  ") and not l.startswith("   ")}
    for page in sorted(pages):
        rel = os.path.relpath(page, ROOT)
        with open(page, encoding="utf-8") as f:
            text = f.read()
        for n, (line, code, info) in enumerate(split_blocks(text), 1):
            if code:
                if commands is not None and info in ("sh", "bash", "console", "shell"):
                    for m in re.finditer(r"(?:^|[\s;(|&])neuroquad\s+([a-z][a-z-]*)", line):
                        if m.group(1) not in commands:
                            problems.append(f"{rel}:{n}: `neuroquad {m.group(1)}` is not a command of `neuroquad --help`")
                continue
            stripped = re.sub(r"`[^`]*`", "", line)
            for m in LINK.finditer(stripped):
                target = m.group(1)
                if re.match(r"^[a-z][a-z0-9+.-]*:", target):
                    continue
                path, _, anchor = target.partition("#")
                dest = page if path == "" else os.path.normpath(os.path.join(os.path.dirname(page), path))
                if not os.path.exists(dest):
                    problems.append(f"{rel}:{n}: broken link {target}")
                    continue
                if not os.path.realpath(dest).startswith(os.path.realpath(ROOT)):
                    problems.append(f"{rel}:{n}: link {target} leaves the book (name the file in code instead)")
                    continue
                if anchor:
                    if dest not in cache:
                        cache[dest] = anchors(dest) if dest.endswith(".md") else set()
                    if anchor not in cache[dest]:
                        problems.append(f"{rel}:{n}: no heading #{anchor} in {os.path.relpath(dest, ROOT)}")
    with open(os.path.join(ROOT, "SUMMARY.md"), encoding="utf-8") as f:
        listed = {os.path.normpath(os.path.join(ROOT, t)) for t in re.findall(r"\]\(([^)]+\.md)\)", f.read())}
    for page in pages:
        if os.path.basename(page) != "SUMMARY.md" and page not in listed:
            problems.append(f"{os.path.relpath(page, ROOT)}: not listed in SUMMARY.md")
    for p in problems:
        print(p)
    print(f"book check: {len(pages)} pages, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
