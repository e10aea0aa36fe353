"""Every code example in the README and in docs/ runs, verbatim, as a test.

The examples are read from the Markdown itself, so the text and the test cannot drift. A fenced
block's info string says how it runs:

- ``rust``: a whole program (``fn main``); the ``tread`` crate includes these files as doctests
  (``cargo test --doc -p tread``), which compile and run them. Here: checked to be programs.
- ``python``: run as a script by the venv's interpreter.
- ``sh``: every command (a line; ``\\`` continues it) runs with ``bash`` and must exit 0.
- ``sh long``: commands that run for minutes to hours (the paper's sweeps, training, benchmarks).
  Each starts verbatim and must still be working, or have finished well, after ``LONG_WINDOW_S``
  (``BUILD_WINDOW_S`` for ``cargo`` and ``maturin``, which check their arguments before they
  compile); then it is stopped (SIGTERM, then SIGKILL). A wrong flag, file or name fails at once.
- ``sh setup``: the README's two set-up commands; the suite is one of them, so it checks that
  both exist and that ``.ci/run`` calls the test command.
- ``sh cluster``: run by ``tests/slurm.rs`` on the single-node cluster it starts.

Every command runs in a scratch copy of the repository's files (the venv is linked in; the build
is not, so a ``cargo`` example builds apart), with the built ``tread`` first on ``PATH``, so
nothing an example writes lands in the checkout. Files an example names as the user's own
(``my_robot.xml``, ``path/to/...``) are made there from the shipped first-order robot. An
example that reads ``../shared`` is skipped, saying so, when that folder is absent.

Phases: the commands that train (``scripts/train``) need torch, which CI removes after the
training tests, so ``scripts/test`` runs them in its training phase (``-k needs_torch``) and the
rest after the package is built (``-k "not needs_torch"``).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SHARED = REPO.parent / "shared"
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md")), REPO / "training" / "README.md",
        REPO / "bindings" / "python" / "README.md"]
KINDS = {"rust", "python", "sh", "sh long", "sh setup", "sh cluster"}
LONG_WINDOW_S = float(os.environ.get("TREAD_DOCS_LONG_WINDOW_S", "6"))
# cargo and maturin check the package and target they are given before compiling anything
BUILD_WINDOW_S = 3.0
COMMAND_TIMEOUT_S = 900

FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```", re.S | re.M)


@dataclass
class Block:
    path: Path
    line: int
    kind: str
    text: str

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(REPO)}:{self.line}"


def blocks() -> list[Block]:
    out = []
    for path in DOCS:
        text = path.read_text()
        for m in FENCE.finditer(text):
            line = text[: m.start()].count("\n") + 1
            out.append(Block(path, line, m.group(1).strip(), m.group(2)))
    return out


def commands(block: Block) -> list[str]:
    """The block's commands: a line each, with ``\\`` continuations joined; comment lines skipped."""
    out, cur = [], ""
    for raw in block.text.splitlines():
        cur += raw
        if cur.endswith("\\"):
            cur = cur[:-1] + " "
            continue
        if cur.strip() and not cur.lstrip().startswith("#"):
            out.append(cur.strip())
        cur = ""
    return out


def tread_bin() -> Path:
    p = Path(os.environ.get("TREAD_BIN", REPO / "target" / "debug" / "tread"))
    if not p.exists():
        pytest.fail(f"the tread binary is not built: {p} (scripts/test builds it; TREAD_BIN overrides it)")
    return p


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory) -> Path:
    """A scratch copy of the repository's files (tracked, and new ones not ignored), with the venv linked in."""
    base = tmp_path_factory.mktemp("docs")
    work = base / "work"
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=REPO, check=True, capture_output=True).stdout
    for rel in filter(None, files.decode().split("\0")):
        src = REPO / rel
        if not src.is_file():
            continue  # deleted in the work tree
        dst = work / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst)
    if (REPO / ".venv").exists():
        (work / ".venv").symlink_to(REPO / ".venv")
    if SHARED.is_dir():
        (base / "shared").symlink_to(SHARED)
    # the user's own robot in the examples: the shipped first-order drive under the names they use
    robot = REPO / "mjcf" / "diff_drive_first_order.xml"
    for name in ("my_robot.xml", "path/to/my_robot.xml"):
        (work / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(robot, work / name)
    bindir = base / "bin"
    bindir.mkdir()
    built = Path(os.environ.get("TREAD_BIN", REPO / "target" / "debug" / "tread"))
    if built.exists():  # not yet in the training phase, whose examples do not call it
        (bindir / "tread").symlink_to(built)
    return work


def env_for(work: Path) -> dict[str, str]:
    env = dict(os.environ)
    venv = REPO / ".venv" / "bin"
    env["PATH"] = os.pathsep.join([str(work.parent / "bin"), str(venv), env.get("PATH", "")])
    # the suite has built and installed the Python package already: set-up steps do not rebuild it
    env["TREAD_PYTHON_EXTENSION"] = "0"
    env.setdefault("RUST_LOG", "warn")
    return env


def needs_shared(text: str) -> bool:
    return "../shared" in text


def needs_torch(text: str) -> bool:
    # training, its tests, and scoring a card under the protocol (the environments import torch)
    return "scripts/train" in text or "training/tests" in text or "tread_training evaluate" in text


def cases(kinds: set[str], torch: bool) -> list:
    out = []
    for b in blocks():
        if b.kind not in kinds:
            continue
        units = commands(b) if b.kind.startswith("sh") else [b.text]
        for i, unit in enumerate(units):
            if needs_torch(unit) != torch:
                continue
            marks = [pytest.mark.skip(reason=f"{b.where} reads ../shared, which is absent")] if (
                needs_shared(unit) and not SHARED.is_dir()) else []
            out.append(pytest.param(b, unit, id=f"{b.where}#{i + 1}", marks=marks))
    return out


def test_every_block_says_how_it_runs():
    unknown = [f"{b.where}: ```{b.kind}" for b in blocks() if b.kind not in KINDS]
    assert not unknown, f"blocks with no known way to run (one of {sorted(KINDS)}): {unknown}"
    assert len(blocks()) >= 12, "the README and docs hold the examples"


def test_rust_blocks_are_programs_the_doctests_run():
    rust = [b for b in blocks() if b.kind == "rust"]
    assert rust, "the README shows the Rust API"
    for b in rust:
        assert re.search(r"^fn main\(\)", b.text, re.M), f"{b.where}: a Rust example is a whole program (fn main)"
    lib = (REPO / "crates" / "tread" / "src" / "lib.rs").read_text()
    for path in {b.path for b in rust}:
        rel = os.path.relpath(path, REPO / "crates" / "tread" / "src")
        assert f'include_str!("{rel}")' in lib, f"crates/tread/src/lib.rs includes {rel} as doctests"


def test_setup_commands_exist():
    setup = [b for b in blocks() if b.kind == "sh setup"]
    assert len(setup) == 1 and setup[0].path.name == "README.md", "one set-up block, in the README"
    cmds = commands(setup[0])
    assert [c.split("#")[0].split() for c in cmds] == [["bash", "scripts/demo"], ["bash", "scripts/test"]], cmds
    assert "scripts/test" in (REPO / ".ci" / "run").read_text(), ".ci/run calls the test command"


def run_to_the_end(argv: list[str], what: str, work: Path) -> None:
    """Runs `argv` in the sandbox to its end: it must exit 0."""
    r = subprocess.run(argv, cwd=work, env=env_for(work), capture_output=True, text=True, timeout=COMMAND_TIMEOUT_S)
    assert r.returncode == 0, f"{what} exited {r.returncode}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"


@pytest.mark.parametrize(("block", "code"), cases({"python"}, torch=False))
def test_python_example(block, code, sandbox):
    script = sandbox.parent / "example.py"
    script.write_text(code)
    run_to_the_end([sys.executable, str(script)], f"the example of {block.where}", sandbox)


@pytest.mark.parametrize(("block", "cmd"), cases({"sh"}, torch=False))
def test_shell_example(block, cmd, sandbox):
    run_to_the_end(["bash", "-eo", "pipefail", "-c", cmd], f"`{cmd}`", sandbox)


def run_long(cmd: str, work: Path) -> None:
    """Starts `cmd` and lets it work for LONG_WINDOW_S (BUILD_WINDOW_S for a build): it must not
    have failed by then."""
    window = BUILD_WINDOW_S if cmd.split()[0] in ("cargo", "maturin") else LONG_WINDOW_S
    log = work.parent / "long.log"
    with open(log, "w") as out:
        p = subprocess.Popen(["bash", "-eo", "pipefail", "-c", cmd], cwd=work, env=env_for(work), stdout=out,
                             stderr=subprocess.STDOUT, start_new_session=True)
        try:
            rc = p.wait(timeout=window)
        except subprocess.TimeoutExpired:
            # SIGTERM, not SIGINT: a shell's background jobs ignore SIGINT, and so do their children
            os.killpg(p.pid, signal.SIGTERM)
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
            return
    assert rc == 0, f"`{cmd}` failed within {window} s (exit {rc}):\n{log.read_text()[-4000:]}"


@pytest.mark.parametrize(("block", "cmd"), cases({"sh long"}, torch=False))
def test_long_example_starts(block, cmd, sandbox):
    run_long(cmd, sandbox)


@pytest.mark.parametrize(("block", "cmd"), cases({"sh long"}, torch=True))
def test_long_example_starts_needs_torch(block, cmd, sandbox):
    run_long(cmd, sandbox)


def test_a_long_example_that_fails_is_caught(sandbox):
    """The window catches a command that fails at once (a wrong flag), and lets a slow one run."""
    with pytest.raises(AssertionError, match="failed within"):
        run_long("tread bench run city_first_order --no-such-flag", sandbox)
    started = time.monotonic()
    run_long("sleep 600", sandbox)
    assert time.monotonic() - started < LONG_WINDOW_S + 30
