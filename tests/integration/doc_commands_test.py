# SPDX-License-Identifier: MIT
"""The command blocks of README.md and docs/*.md, run as written: every ```sh block, in document
order, in one fresh directory per document (a reader follows a page from its top), with bash -e.

A block is run unless the HTML comment lines right above its fence say otherwise:
    <!-- doc-test: skip: REASON -->     not runnable here (hardware, a site's broker, a synopsis)
    <!-- doc-test: given: COMMAND -->   run first, for what the block takes as given (a survey)
    <!-- doc-test: expect: REGEX -->    the block's output must match (re.search, multiline)
`csipos` is doc_commands/csipos, which adds test sizes where a command leaves them at their
defaults and puts the live commands on this test's broker port; `mosquitto` starts that broker.
A block's background commands must end by themselves with status 0 (the broker is stopped).
The Python blocks run elsewhere: docs/python.md's walk-throughs in python/tests, the h5py
snippet of docs/dataset-format.md in h5py_reads_dataset_test.sh.

    doc_commands_test.py CSIPOS ROOT
"""
import os
import pathlib
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

SHELL_LANGUAGES = {"sh", "bash", "shell"}
MARKER = re.compile(r"^<!-- doc-test: (skip|given|expect): (.*) -->$")
BLOCK_TIMEOUT_S = 600


class block:
    def __init__(self, doc, line, language, code, markers):
        self.doc, self.line, self.language, self.code = doc, line, language, code
        self.skip = [v for k, v in markers if k == "skip"]
        self.given = [v for k, v in markers if k == "given"]
        self.expect = [v for k, v in markers if k == "expect"]

    def where(self):
        return f"{self.doc}:{self.line}"


def blocks_of(path, root):
    """Every fenced block of a Markdown file with the doc-test markers right above it."""
    lines = path.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        fence = re.match(r"^```(\w*)\s*$", lines[i])
        if not fence:
            i += 1
            continue
        start = i
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        if j == len(lines):
            sys.exit(f"doc_commands: {path}:{start + 1}: a code fence is never closed")
        markers, k = [], start - 1
        while k >= 0 and lines[k].startswith("<!-- doc-test"):
            m = MARKER.match(lines[k])
            if not m:
                sys.exit(f"doc_commands: {path}:{k + 1}: '{lines[k]}' is not <!-- doc-test: skip|given|expect: ... -->")
            markers.insert(0, (m.group(1), m.group(2)))
            k -= 1
        out.append(block(path.relative_to(root), start + 1, fence.group(1), "\n".join(lines[start + 1:j]) + "\n", markers))
        i = j + 1
    return out


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_block(b, cwd, env):
    """Runs one block; returns (ok, output)."""
    pid_file = cwd / ".doc-test-broker.pid"
    pid_file.unlink(missing_ok=True)
    env = dict(env, DOC_TEST_PORT=str(free_port()), DOC_TEST_BROKER_PID=str(pid_file))
    # Each background command's pid is kept (a line ending in `&`, before any comment), and the
    # epilogue waits for every one but the broker: each must end by itself, with status 0.
    code = re.sub(r"^(.*[^&])&([ \t]+#.*)?$", r"\1& doc_test_jobs+=($!)\2", b.code, flags=re.M)
    script = "set -euo pipefail\ndoc_test_jobs=()\n" + "".join(g + "\n" for g in b.given) + code + """
broker=$(cat .doc-test-broker.pid 2>/dev/null || true)
for job in "${doc_test_jobs[@]}"; do
  [[ $job == "$broker" ]] && continue
  wait "$job" || { echo "doc_commands: a background command (pid $job) exited with status $?" >&2; exit 1; }
done
[[ -z $broker ]] || kill "$broker"
"""
    (cwd / ".doc-test-block.sh").write_text(script)
    started = time.monotonic()
    proc = subprocess.Popen(["bash", ".doc-test-block.sh"], cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        output, _ = proc.communicate(timeout=BLOCK_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        output, _ = proc.communicate()
        return False, output + f"\ndoc_commands: timed out after {BLOCK_TIMEOUT_S} s"
    finally:
        try:  # whatever the block left running (a broker, a service) goes with it
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    print(f"  {b.where()}: exit {proc.returncode} in {time.monotonic() - started:.0f} s")
    if proc.returncode != 0:
        return False, output
    for pattern in b.expect:
        if not re.search(pattern, output, re.M):
            return False, output + f"\ndoc_commands: the output does not match '{pattern}'"
    return True, output


def main():
    csipos, root = pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2]).resolve()
    wrappers = pathlib.Path(__file__).resolve().parent / "doc_commands"
    docs = [root / "README.md"] + sorted((root / "docs").glob("*.md"))
    have_broker = shutil.which("mosquitto", path="/usr/sbin:/usr/bin") is not None
    env = dict(os.environ, PATH=f"{wrappers}:{os.environ['PATH']}", DOC_TEST_CSIPOS=str(csipos))
    failures, ran, skipped = [], 0, 0
    for doc in docs:
        runnable = [b for b in blocks_of(doc, root) if b.language in SHELL_LANGUAGES]
        with tempfile.TemporaryDirectory(prefix="doc-commands-") as tmp:
            cwd = pathlib.Path(tmp)
            # The README's `csipos=build/apps/csipos/csipos`, from the clone's top: the same wrapper.
            (cwd / "build/apps/csipos").mkdir(parents=True)
            (cwd / "build/apps/csipos/csipos").symlink_to(wrappers / "csipos")
            for b in runnable:
                if b.skip:
                    skipped += 1
                    print(f"  {b.where()}: skipped: {b.skip[0]}")
                    continue
                if re.search(r"^\s*mosquitto\b", b.code, re.M) and not have_broker:
                    skipped += 1
                    print(f"  {b.where()}: skipped: mosquitto is not installed (scripts/setup.sh installs it)")
                    continue
                ran += 1
                ok, output = run_block(b, cwd, env)
                if not ok:
                    failures.append(b.where())
                    print(f"FAIL: {b.where()}: the block as written fails; its output:\n{output[-6000:]}", file=sys.stderr)
    print(f"doc_commands: {ran} blocks run, {skipped} skipped (each says why), {len(failures)} failed")
    if ran == 0:
        sys.exit("doc_commands: no block ran: is the document tree there?")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
