"""The PPO results page is generated from its run's files: ``ppo_page.py --check`` passes on the
committed page and fails when one number in its block changes (the training itself never runs
in tests)."""

import shutil
import subprocess
import sys

from conftest import ROOT

SCRIPT = ROOT / "python" / "examples" / "ppo_page.py"
PAGE = ROOT / "docs" / "src" / "results" / "ppo.md"


def check(run, page):
    return subprocess.run([sys.executable, str(SCRIPT), str(run), "--page", str(page), "--check"],
                          capture_output=True, text=True)


def test_the_committed_block_is_what_its_run_files_say_and_a_changed_number_fails(tmp_path):
    run = PAGE.parent / "ppo"
    assert check(run, PAGE).returncode == 0, check(run, PAGE).stderr
    text = PAGE.read_text()
    block = text[text.index("<!-- ppo:result -->"):]
    i = next(k for k, c in enumerate(block) if c.isdigit() and block[k - 1] == " ")
    changed = text.replace(block, block[:i] + str((int(block[i]) + 1) % 10) + block[i + 1:])
    page = tmp_path / "ppo.md"
    page.write_text(changed)
    shutil.copytree(run, tmp_path / "ppo")
    r = check(tmp_path / "ppo", page)
    assert r.returncode == 1 and "differs" in r.stderr, r.stderr
