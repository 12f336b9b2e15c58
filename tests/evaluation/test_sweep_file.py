"""Sweep files and the command line: a sweep's trees (relative to its file), axes and seeds; every problem
a one-line error naming the file and line, before anything runs."""

import re
from pathlib import Path

import pytest

from fcbt.cli.conventions import EXIT_USAGE
from fcbt.cli.main import main
from fcbt.evaluation.sweep import SweepError, SweepSpec
from fcbt.evaluation.sweep_file import SweepFileError, load_sweep

GOOD = """fcbt_sweep: 1
name: grasp robustness
trees: [../tasks/grasp.yaml, ../tasks/grasp_any_colour.yaml]
variations: [default, wide]
sensors: [ideal, sr300]
seeds: {start: 100, count: 3}
max_ticks: 50
"""


def write(tmp_path: Path, text: str) -> Path:
    (tmp_path / "sweeps").mkdir(exist_ok=True)
    path = tmp_path / "sweeps" / "robust.yaml"
    path.write_text(text)
    return path


def test_a_sweep_file_gives_every_axis_with_trees_relative_to_it(tmp_path):
    spec = load_sweep(write(tmp_path, GOOD))
    assert spec.trees == (
        tmp_path / "sweeps" / "../tasks/grasp.yaml",
        tmp_path / "sweeps" / "../tasks/grasp_any_colour.yaml",
    )
    assert spec.labels == ("../tasks/grasp.yaml", "../tasks/grasp_any_colour.yaml")
    assert (spec.variations, spec.sensors, spec.seeds, spec.max_ticks) == (
        ("default", "wide"),
        ("ideal", "sr300"),
        (100, 101, 102),
        50,
    )
    assert spec.name == "grasp robustness" and spec.episodes == 24
    short = load_sweep(write(tmp_path, "fcbt_sweep: 1\ntrees: [a.yaml]\nseeds: [4, 2]\n"))
    assert (short.name, short.variations, short.sensors, short.seeds) == ("robust", ("default",), ("ideal",), (4, 2))
    assert short.perturbations == ("none",)


def test_a_sweep_runs_each_set_of_perturbations_named_as_reports_name_them(tmp_path):
    perturbed = load_sweep(write(tmp_path, GOOD + 'perturbations: [none, "slip, moved", clutter]\n'))
    assert perturbed.perturbations == ("none", "moved,slip", "clutter") and perturbed.episodes == 72
    with pytest.raises(SweepError, match="perturbations list 'moved,slip' twice"):
        SweepSpec((Path("a.yaml"),), perturbations=("moved,slip", "slip,moved"))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (GOOD.replace("fcbt_sweep: 1", "fcbt_sweep: 2"), ":1: needs 'fcbt_sweep: 1' (got 2)"),
        (GOOD + "worlds: [grasp]\n", ":8: unknown key 'worlds' in a sweep file"),
        (GOOD.replace("[default, wide]", "[default, stormy]"), ":4: each of variations must be one of"),
        (GOOD.replace("[ideal, sr300]", "[]"), ":5: sensors must be a non-empty list"),
        (GOOD.replace("{start: 100, count: 3}", "{start: 100}"), ":6: seeds must be a list of seeds or"),
        (GOOD.replace("{start: 100, count: 3}", "[1, 1]"), "the sweep's seeds list 1 twice"),
        (GOOD.replace("max_ticks: 50", "max_ticks: 0"), ":7: max_ticks must be a whole number of at least 1"),
        (GOOD + "perturbations: [none, wind]\n", ":8: unknown perturbation 'wind'; perturbations: moved, slip"),
        (GOOD + "perturbations: slip\n", ":8: perturbations must be a non-empty list"),
        ("fcbt_sweep: 1\nseeds: [1]\n", "needs 'trees'"),
        ("- a\n- b\n", "a sweep file is a mapping"),
    ],
)
def test_a_malformed_sweep_file_is_an_error_naming_its_line(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(SweepFileError, match=None) as raised:
        load_sweep(path)
    said = str(raised.value)
    assert re.match(rf"{re.escape(str(path))}(:\d+:\d+)?: ", said)  # FILE:LINE:COL: where it is located
    assert message in re.sub(r"(:\d+):\d+:", r"\1:", said)  # the cases give FILE:LINE: without the column


def test_a_spec_refuses_unknown_axes_and_empty_ones():
    with pytest.raises(SweepError, match="unknown sensor 'sr3000'"):
        SweepSpec((Path("a.yaml"),), sensors=("sr3000",))
    with pytest.raises(SweepError, match="at least one of its seeds"):
        SweepSpec((Path("a.yaml"),), seeds=())


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ([], "give a sweep file or --trees"),
        (["missing.yaml"], "missing.yaml"),
        (["--trees", "tasks/grasp.yaml", "--workers", "0"], "--workers: must be at least 1"),
        (["--trees", "tasks/grasp.yaml", "--timeout", "0"], "--timeout: must be a number of seconds more than 0"),
        (["--trees", "tasks/grasp.yaml", "--retries", "-1"], "--retries: must be at least 0"),
        (["--trees", "tasks/grasp.yaml", "--perturbations", "none", "wind"], "unknown perturbation 'wind'"),
    ],
)
def test_sweep_usage_errors_are_one_line_and_run_nothing(tmp_path, capsys, arguments, message):
    out = tmp_path / "out"
    assert main(["sweep", *arguments, "--out", str(out)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_the_shipped_sweep_file_loads_and_names_trees_that_exist():
    root = Path(__file__).resolve().parents[2]
    spec = load_sweep(root / "sweeps" / "grasp_robustness.yaml")
    assert spec.episodes == 400 and all(tree.is_file() for tree in spec.trees)


def test_every_problem_of_a_sweep_file_is_said_at_once(tmp_path):
    text = GOOD.replace("variations:", "variatons:").replace("max_ticks: 50", "max_ticks: 0")
    path = write(tmp_path, text)
    with pytest.raises(SweepFileError) as raised:
        load_sweep(path)
    lines = str(raised.value).splitlines()
    assert len(lines) == 2, lines
    assert lines[0].startswith(f"{path}:4:1: unknown key 'variatons' in a sweep file")
    assert lines[1] == f"{path}:7:1: max_ticks must be a whole number of at least 1, got 0"


def test_the_command_line_perturbation_sets_replace_the_files(tmp_path):
    from fcbt.cli.main import build_parser
    from fcbt.cli.sweeps import _spec

    path = write(tmp_path, GOOD + "perturbations: [slip]\n")
    args = build_parser().parse_args(["sweep", str(path), "--perturbations", "none", "slip,moved"])
    assert _spec(args).perturbations == ("none", "moved,slip")
    assert _spec(build_parser().parse_args(["sweep", str(path)])).perturbations == ("slip",)
