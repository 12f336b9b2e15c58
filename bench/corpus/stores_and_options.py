"""Corpus cases of the store class (bad files in the episode store of ``fcbt eval``: each must be named in a
warning and its episode computed again), the printed class (commands fcbt prints for a shell, of paths
holding ``;``, ``$(...)``, backticks and quotes: pasted, they must run nothing but the command) and the
options class (counts, seeds, sizes and ports out of range, options without the option they need, a port
in use, an upgrade of a truncated file and a batch with a broken dataset, masks for a demo without depth)."""

from __future__ import annotations

import functools
import json
import shutil
import socket
import subprocess
import threading
from pathlib import Path

import numpy as np

from bench.corpus.runner import ROOT, Case, Outcome

GRASP_TREE = str(ROOT / "tasks" / "grasp.yaml")
GRASP = ROOT / "datasets" / "grasp"
HOSTILE = "run; touch pasted $(touch pasted) `touch pasted` 'q \"d"  # pasted, each would create "pasted"
EVAL = ["eval", GRASP_TREE, "--episodes", "1", "--seed", "5", "--max-ticks", "3", "--quiet"]
EVAL += ["--store", "{w}/store", "--out", "{w}/r.json"]
_PLANNING = threading.Lock()
_HELD: list[socket.socket] = []  # a port kept in use while the cases run


def _job():
    """The one job of ``EVAL``, keyed as fcbt eval keys it (planned once, whichever case's thread asks first)."""
    with _PLANNING:
        return _planned()


@functools.cache
def _planned():
    from fcbt.evaluation.episode_job import load_keyed_tree
    from fcbt.evaluation.evaluate import plan_jobs

    (job,) = plan_jobs(GRASP_TREE, load_keyed_tree(GRASP_TREE), "default", "ideal", [5], 3)
    return job


def _key_path(work: Path) -> Path:
    """Where the store of ``EVAL`` keeps its one episode."""
    from fcbt.evaluation.episode_store import EpisodeStore

    return EpisodeStore(work / "store").path(_job().key)


def _stored(**changes) -> bytes:
    """The stored file of the key with its fields (``episode_NAME``: the episode's) changed."""
    episode = {"seed": 5, "success": False, "outcome": "failure", "task_success": False, "ticks": 3, "seconds": 1.0}
    episode |= {"object_position_m": [0.0, 0.0, 0.8], "object_yaw_deg": 0.0, "failure": "", "leaf_ticks": {}}
    episode |= {name: None for name in ("final_alignment_mm", "final_alignment_deg", "true_error_mm", "true_error_deg")}
    episode |= {"leaf_names": {}, "alignment_trace": []}
    stored = {"format": 1, "key": _job().key.as_dict(), "fcbt_version": "0", "stored_at": "now", "episode": episode}
    for name, value in changes.items():
        (stored["episode"] if name.startswith("episode_") else stored)[name.removeprefix("episode_")] = value
    return json.dumps(stored).encode()


def _store_file(content):
    """Setup: the store holding the episode's file with ``content`` (bytes, or ``content()`` for them)."""

    def setup(work: Path, marker: Path) -> None:
        path = _key_path(work)
        path.parent.mkdir(parents=True)
        path.write_bytes(content() if callable(content) else content)

    return setup


def _recomputed(work: Path, outcome: Outcome, stdout: str, stderr: str) -> None:
    """The bad file was named in a warning and replaced by the episode computed again."""
    from fcbt.evaluation.episode_store import EpisodeStore

    path = _key_path(work)
    others = [p.name for p in path.parent.glob("*.json") if p != path]
    if others:
        outcome.flag("other", f"fcbt eval stored {others} beside {path.name}: another key (did fcbt change meanwhile?)")
    if f"{path}: not a stored episode" not in stderr:
        outcome.flag("unlocated", f"no warning naming {path.name}: {stderr.strip()[-200:]}")
    warnings = []
    if EpisodeStore(path.parent, warn=warnings.append).get(_job().key) is None or warnings:
        outcome.flag("other", f"{path.name} was not replaced by the episode computed again")


def store_cases() -> list[Case]:
    """Bad files where ``fcbt eval`` finds its one stored episode; a store that cannot be used at all."""
    files = {
        "not JSON": b'{"key": ',
        "binary": b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe",
        "empty": b"",
        "nested 100000 deep": b"[" * 100_000 + b"]" * 100_000,
        "a list": b"[1, 2]",
        "a number of 5000 digits": b'{"format": ' + b"9" * 5000 + b"}",
        "ticks a string": lambda: _stored(episode_ticks="3"),
        "success a number": lambda: _stored(episode_success=1),
        "seed true": lambda: _stored(episode_seed=True),
        "trace a mapping": lambda: _stored(episode_alignment_trace={"a": 1}),
        "leaf names nested": lambda: _stored(episode_leaf_names={"a": {"b": {"c": {"d": {"e": 1}}}}}),
        "an unknown field": lambda: _stored(code="__import__('os').system('touch pasted')"),
        "no episode": lambda: json.dumps({"format": 1, "key": _job().key.as_dict()}).encode(),
        "a string of 20000": lambda: _stored(episode_failure="x" * 20_000),
        "another seed": lambda: _stored(episode_seed=6),
        "another format": lambda: _stored(format=99),
        "another key": lambda: _stored(key={**_job().key.as_dict(), "seed": 6}),
    }
    cases = [
        Case(
            "store",
            f"store: {name}",
            EVAL,
            _store_file(content),
            expect="any",
            outputs=("store", "r.json", "r.png"),
            check=_recomputed,
            timeout_s=240,
        )
        for name, content in files.items()
    ]

    def a_folder(work: Path, marker: Path) -> None:
        _key_path(work).mkdir(parents=True)

    def a_file(work: Path, marker: Path) -> None:
        (work / "store").write_text("keep me")

    cases += [
        Case("store", "store: the episode's file a folder", EVAL, a_folder, locate=(".json",), timeout_s=240),
        Case("store", "store: the store a file", EVAL, a_file, locate=("{w}/store",), timeout_s=240),
    ]
    return cases


def _words(line: str, cwd: Path) -> list[str]:
    """The words a POSIX shell makes of ``line`` pasted into it (printf shows them; the command is not run)."""
    result = subprocess.run(["sh", "-c", f"printf '%s\\0' {line}"], cwd=cwd, capture_output=True, text=True)
    if result.returncode != 0:
        return [f"(the shell failed: {result.stderr[:80]})"]
    return result.stdout.split("\0")[:-1]


def _pasted(find, expected) -> callable:
    """A check: the command ``find(stdout, stderr)`` picks out, pasted into a shell, is ``expected(work)``
    word for word and runs nothing (no "pasted" file appears)."""

    def check(work: Path, outcome: Outcome, stdout: str, stderr: str) -> None:
        line = find(stdout, stderr)
        if line is None:
            outcome.flag("other", f"no command printed: {(stdout + stderr).strip()[-200:]}")
            return
        words = _words(line, work)
        if (work / "pasted").exists():
            outcome.flag("code", f"pasting {line[:120]!r} ran a command")
        if words != expected(work):
            outcome.flag("other", f"pasted, {line[:120]!r} is {words}, not {expected(work)}")

    return check


def _after(prefix: str, stream: str = "out", quoted: bool = False):
    """What follows ``prefix`` in stdout (or stderr) to the end of its line, or (``quoted``) to the closing
    backtick that ends the output."""

    def find(stdout: str, stderr: str) -> str | None:
        text = stdout if stream == "out" else stderr
        if prefix not in text:
            return None
        rest = text.partition(prefix)[2]
        return rest.rstrip().removesuffix("`") if quoted else rest.split("\n")[0]

    return find


def _run_folder(name: str):
    def setup(work: Path, marker: Path) -> None:
        (work / name).mkdir()
        (work / name / "run.rrd").write_bytes(b"")

    return setup


def _old_layout(name: str):
    def setup(work: Path, marker: Path) -> None:
        from fcbt.demos.schema import DEPTH

        (work / name / "meta").mkdir(parents=True)
        features = {DEPTH: {"dtype": "float32", "info": {"fcbt_schema_version": 1}}}
        (work / name / "meta" / "info.json").write_text(json.dumps({"codebase_version": "v3.0", "features": features}))

    return setup


def _grasp_as(name: str):
    def setup(work: Path, marker: Path) -> None:
        shutil.copytree(GRASP, work / name)

    return setup


def printed_cases() -> list[Case]:
    """Commands fcbt prints, for paths that a shell would otherwise split or run."""
    from fcbt.run.viewer import viewer_binary

    names = {
        "semicolon, $(), backticks, quotes": HOSTILE,
        "a newline": "run\ntouch pasted",
        "a glob and a tilde": "~ * ?",
        "a leading dash": "-rf run",
    }
    cases = []
    for label, name in names.items():
        cases.append(
            Case(
                "printed",
                f"view --dry-run: {label}",
                ["view", f"{{w}}/{name}", "--dry-run"],
                _run_folder(name),
                expect="any",
                check=_pasted(
                    lambda out, err: out.strip() or None,
                    lambda w, n=name: [str(viewer_binary()), str(w / n / "run.rrd")],
                ),
            )
        )
        cases.append(
            Case(
                "printed",
                f"demo info of an old layout: {label}",
                ["demo", "info", f"{{w}}/{name}"],
                _old_layout(name),
                locate=("info.json",),
                check=_pasted(
                    _after("in place with `", "err", quoted=True),
                    lambda w, n=name: ["fcbt", "demo", "upgrade", str(w / n)],
                ),
            )
        )
    masked = "masks; touch pasted $(touch pasted)"
    cases.append(
        Case(
            "printed",
            "demo mask --replace: the commands it suggests",
            ["demo", "mask", f"{{w}}/{masked}", "--replace"],
            _grasp_as(masked),
            expect="any",
            outputs=(masked,),
            timeout_s=300,
            check=_pasted(
                _after("check them: "), lambda w: ["fcbt", "demo", "show", str(w / masked), "--out", "masks.png"]
            ),
        )
    )
    return cases


def _no_depth(work: Path, marker: Path) -> None:
    from fcbt.demos.dataset import write_demo
    from fcbt.demos.schema import ACTION, DEPTH, MASK, RGB, STATE, action_vector, state_vector
    from fcbt.perception import se3
    from tests.demos.test_demo_dataset import CAMERA

    rng = np.random.default_rng(0)
    shape = (CAMERA.height, CAMERA.width)
    frames = [
        {
            RGB: rng.integers(0, 256, (*shape, 3), dtype=np.uint8),
            DEPTH: np.zeros(shape, np.float32),
            MASK: np.zeros(shape, np.uint8),
            STATE: state_vector(se3.from_rotvec([0, 0, 0], [0, 0, 0.3 + 0.01 * i]), 0.03),
            ACTION: action_vector(np.eye(4), 1.0),
            "task": "grasp",
        }
        for i in range(4)
    ]
    write_demo(work / "flat", CAMERA, (), 20, [frames])


def _schema1(*names: str, truncate: str | None = None):
    def setup(work: Path, marker: Path) -> None:
        from tests.demos.test_upgrade import write_schema1

        write_schema1(work / names[0])
        for name in names[1:]:
            shutil.copytree(work / names[0], work / name)
        if truncate is not None:
            data = sorted((work / truncate / "data").glob("*/*.parquet"))[0]
            data.write_bytes(data.read_bytes()[: data.stat().st_size // 2])

    return setup


def _upgraded(name: str):
    def check(work: Path, outcome: Outcome, stdout: str, stderr: str) -> None:
        if f"{work / name}: upgraded to the current layout" not in stdout:
            outcome.flag("other", f"the batch did not go on to {name}: {stdout.strip()[-200:]}")

    return check


def _option(name: str, argv: list[str], locate: str, setup=None, **fields) -> Case:
    return Case("options", name, argv, setup, locate=(locate,), **fields)


def option_cases() -> list[Case]:
    """Options out of range or without the one they need, and the new commands' bad input."""
    if not _HELD:
        held = socket.socket()
        held.bind(("127.0.0.1", 0))
        held.listen()
        _HELD.append(held)
    in_use = str(_HELD[0].getsockname()[1])
    record = ["record", "grasp", "--out", "{w}/d"]
    mask = ["demo", "mask", "{w}/grasp"]
    cases = [
        _option("record --episodes 10^11", [*record, "--episodes", "100000000000"], "--episodes"),
        _option("record --episodes 10001", [*record, "--episodes", "10001"], "--episodes"),
        _option("record --width 100000", [*record, "--width", "100000"], "--width"),
        _option("record --height 5000", [*record, "--height", "5000"], "--height"),
        _option("record --seed -1", [*record, "--seed", "-1"], "--seed"),
        _option("record --seed 2^31", [*record, "--seed", "2147483648"], "--seed"),
        _option("record --spread-yaw-deg without --spread", [*record, "--spread-yaw-deg", "30"], "--spread-yaw-deg"),
        _option("record --spread-mm without --spread", [*record, "--spread-mm", "5"], "--spread-mm"),
        _option(
            "record --spread --spread-yaw-deg 500", [*record, "--spread", "--spread-yaw-deg", "500"], "--spread-yaw-deg"
        ),
        _option("record --spread --spread-mm nan", [*record, "--spread", "--spread-mm", "nan"], "--spread-mm"),
        _option("run --seed -1", ["run", GRASP_TREE, "--sim", "--seed", "-1"], "--seed"),
        _option("run --seed 10^12", ["run", GRASP_TREE, "--sim", "--seed", "1000000000000"], "--seed"),
        _option("run --seed 1e3", ["run", GRASP_TREE, "--sim", "--seed", "1e3"], "--seed"),
        _option("run --max-ticks 10^10", ["run", GRASP_TREE, "--sim", "--max-ticks", "10000000000"], "--max-ticks"),
        _option("eval --seed -1", ["eval", GRASP_TREE, "--seed", "-1", "--out", "{w}/r.json"], "--seed"),
        _option("eval --episodes 10^9", ["eval", GRASP_TREE, "--episodes", "1000000000"], "--episodes"),
        _option("eval --workers 10^6", ["eval", GRASP_TREE, "--workers", "1000000"], "--workers"),
        _option("eval --retries 10^4", ["eval", GRASP_TREE, "--retries", "10000"], "--retries"),
        _option("eval --timeout inf", ["eval", GRASP_TREE, "--timeout", "inf"], "--timeout"),
        _option("eval --max-ticks 10^10", ["eval", GRASP_TREE, "--max-ticks", "10000000000"], "--max-ticks"),
        _option("sweep --seed -1", ["sweep", "--trees", GRASP_TREE, "--seed", "-1"], "--seed"),
        _option("sweep --episodes 10^9", ["sweep", "--trees", GRASP_TREE, "--episodes", "1000000000"], "--episodes"),
        _option("sweep --workers 0", ["sweep", "--trees", GRASP_TREE, "--workers", "0"], "--workers"),
        _option("align-demo --seed -1", ["align-demo", "--seed", "-1", "--out", "{w}/a"], "--seed"),
        _option("align-demo --height 10^6", ["align-demo", "--height", "1000000", "--out", "{w}/a"], "--height"),
        _option(
            "align-demo --max-steps 10^9", ["align-demo", "--max-steps", "1000000000", "--out", "{w}/a"], "--max-steps"
        ),
        _option(
            "convert --fps 10^6",
            ["convert", "folder", "{w}/s", "--task", "t", "--fps", "1000000", "--out", "{w}/d"],
            "--fps",
        ),
        _option(
            "convert robomimic --depth-near nan",
            [
                "convert",
                "robomimic",
                "{w}/s",
                "--task",
                "t",
                "--out",
                "{w}/d",
                "--camera",
                "{w}/c",
                "--depth-near",
                "nan",
            ],
            "--depth-near",
        ),
        _option(
            "convert robomimic --depth-far inf",
            [
                "convert",
                "robomimic",
                "{w}/s",
                "--task",
                "t",
                "--out",
                "{w}/d",
                "--camera",
                "{w}/c",
                "--depth-far",
                "inf",
            ],
            "--depth-far",
        ),
        _option(
            "demo show --episode -5", ["demo", "show", str(GRASP), "--episode", "-5", "--out", "{w}/s.png"], "--episode"
        ),
        _option("demo mask --edit --port 70000", [*mask, "--edit", "--port", "70000"], "--port", _grasp_as("grasp")),
        _option("demo mask --edit --port -1", [*mask, "--edit", "--port", "-1"], "--port", _grasp_as("grasp")),
        _option("demo mask --edit --port http", [*mask, "--edit", "--port", "http"], "--port", _grasp_as("grasp")),
        _option(
            "demo mask --edit --port in use",
            [*mask, "--edit", "--port", in_use],
            f"--port {in_use}",
            _grasp_as("grasp"),
        ),
        _option("demo mask --port without --edit", [*mask, "--port", "9000"], "--port", _grasp_as("grasp")),
        _option("demo mask --episode without --edit", [*mask, "--episode", "1"], "--episode", _grasp_as("grasp")),
        _option("demo mask --edit --episode 99", [*mask, "--edit", "--episode", "99"], "episode", _grasp_as("grasp")),
        _option("demo mask --edit --episode -1", [*mask, "--edit", "--episode", "-1"], "--episode", _grasp_as("grasp")),
        _option(
            "demo mask --names of 100000 characters",
            [*mask, "--replace", "--names", "n" * 100_000],
            "--names",
            _grasp_as("grasp"),
        ),
        _option(
            "demo mask --names with a line break",
            [*mask, "--replace", "--names", "a\nb"],
            "--names",
            _grasp_as("grasp"),
        ),
        _option("demo mask --names repeated", [*mask, "--replace", "--names", "a,a"], "--names", _grasp_as("grasp")),
        _option("demo mask of a demo without depth", ["demo", "mask", "{w}/flat"], "{w}/flat", _no_depth),
        _option(
            "demo mask --edit of a demo without depth", ["demo", "mask", "{w}/flat", "--edit"], "{w}/flat", _no_depth
        ),
        _option(
            "demo upgrade of a truncated data file",
            ["demo", "upgrade", "{w}/old"],
            "{w}/old/data",
            _schema1("old", truncate="old"),
        ),
        Case(
            "options",
            "demo upgrade of a batch with a broken dataset",
            ["demo", "upgrade", "{w}/broken", "{w}/good"],
            _schema1("good", "broken", truncate="broken"),
            locate=("{w}/broken/data",),
            kept=("good",),
            check=_upgraded("good"),
        ),
        Case(
            "options",
            "demo upgrade of a batch with a missing dataset",
            ["demo", "upgrade", "{w}/none", "{w}/good"],
            _schema1("good"),
            locate=("{w}/none",),
            kept=("good",),
            check=_upgraded("good"),
        ),
        _option("demo upgrade of a file", ["demo", "upgrade", "{w}/file"], "{w}/file", _write_file("file")),
        _option("view of a missing hostile path", ["view", f"{{w}}/{HOSTILE}", "--dry-run"], HOSTILE),
    ]
    return cases


def _write_file(name: str):
    def setup(work: Path, marker: Path) -> None:
        (work / name).write_text("not a dataset")

    return setup
