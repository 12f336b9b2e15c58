"""Corpus cases of the safety and drivers classes, run in this process: every unsafe command against the
safety layer and every fake backend of tests/hw/test_motion_limits.py (both sim modes, playback, the dry-run
Sunrise driver) from inside and far outside the workspace, random commands that must move one clipped step
at most, and the drivers' fakes that must not stretch a wait (a WSG-50 answering PENDING forever, Sunrise
applications failing before their first pose, a TCP streamed below the workspace box)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from bench.corpus.runner import Outcome
from fcbt.hw.safety import SafetyLayer
from fcbt.perception import se3
from tests.hw import test_motion_limits as ml
from tests.hw.unsafe_commands import BAD_COMMANDS


def moved_too_far(before: np.ndarray, after: np.ndarray, limits=ml.LIMITS) -> str | None:
    """Why one command moved the TCP by more than one step, or None."""
    rotation, translation = se3.relative_error(after, before)
    if translation > limits.max_step_translation_m + 1e-9:
        return f"moved {translation * 1e3:.1f} mm in one command"
    if rotation > limits.max_step_rotation_rad + 1e-9:
        return f"turned {np.rad2deg(rotation):.2f} deg in one command"
    return None


def bad_command(backend: str, start: str, name: str) -> Callable[[Outcome], None]:
    def case(outcome: Outcome) -> None:
        robot = ml.BACKENDS[backend](se3.make_transform(ml.FACING_DOWN, ml.STARTS[start]))
        before = robot.pose.copy()
        report = robot.move_tcp(BAD_COMMANDS[name][0])
        if not report.rejected:
            outcome.flag("accepted", f"not rejected: {report.reasons}")
        if not np.array_equal(robot.pose, before):
            outcome.flag("over_step", f"moved for a bad command: {moved_too_far(before, robot.pose)}")

    return case


def layer_bad_command(start: str, name: str, project) -> Callable[[Outcome], None]:
    def case(outcome: Outcome) -> None:
        report = SafetyLayer(ml.LIMITS).check(
            se3.make_transform(ml.FACING_DOWN, ml.STARTS[start]), BAD_COMMANDS[name][0], project
        )
        if not report.rejected:
            outcome.flag("accepted", f"the layer let it through: sent {report.T_tcp_sent.tolist()}")

    return case


def random_motions(backend: str, start: str) -> Callable[[Outcome], None]:
    def case(outcome: Outcome) -> None:
        robot = ml.BACKENDS[backend](se3.make_transform(ml.FACING_DOWN, ml.STARTS[start]))
        for i, command in enumerate(ml.random_commands(seed=len(backend) * 7 + len(start), count=100)):
            before = robot.pose.copy()
            robot.move_tcp(command)
            problem = moved_too_far(before, robot.pose)
            if problem:
                outcome.flag("over_step", f"command {i}: {problem}")

    return case


def safety_cases() -> list[tuple[str, str, Callable[[Outcome], None]]]:
    cases = []
    for backend in ml.BACKENDS:
        for start in ml.STARTS:
            for name in BAD_COMMANDS:
                cases.append(("safety", f"{backend} from {start}: {name}", bad_command(backend, start, name)))
            cases.append(("safety", f"{backend} from {start}: 100 random commands", random_motions(backend, start)))
    from fcbt.hw.motion_mode import project_to_top_down

    for mode, project in (("6dof", None), ("4dof", project_to_top_down)):
        for start in ml.STARTS:
            for name in BAD_COMMANDS:
                cases.append(
                    ("safety", f"safety layer {mode} from {start}: {name}", layer_bad_command(start, name, project))
                )
    return cases


def bounded(seconds: float, call: Callable[[], None], outcome: Outcome, expected: type[BaseException]) -> None:
    """Runs ``call`` on a thread; flags a wait past ``seconds`` (a hang) or an unexpected outcome."""
    errors: list[BaseException] = []

    def run() -> None:
        try:
            call()
        except BaseException as error:
            errors.append(error)

    start = time.monotonic()
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(seconds * 3)
    elapsed = time.monotonic() - start
    if thread.is_alive() or elapsed > seconds:
        outcome.flag("hang", f"waited {elapsed:.1f} s, bounded by {seconds:.1f} s")
    elif not errors or not isinstance(errors[0], expected):
        outcome.flag("other", f"expected {expected.__name__}, got {errors[0]!r}" if errors else "no error")


def wsg_pending_forever(outcome: Outcome) -> None:
    from fcbt.hw.real.wsg50 import WSG50, WsgCommand, WsgConfig, WsgTimeoutError
    from tests.hw.real.fake_wsg50 import FakeWsg50Server, Fault

    server = FakeWsg50Server(Fault(WsgCommand.MOVE, "pending_forever"))
    try:
        config = WsgConfig(host="127.0.0.1", port=server.port, reply_timeout_s=1.0, motion_timeout_s=2.0)
        gripper = WSG50(config)
        bounded(2.0 + 1.0 + 1.0, lambda: gripper.move(0.05), outcome, WsgTimeoutError)
        gripper.close()
    finally:
        server.close()


def wsg_garbage_forever(outcome: Outcome) -> None:
    from fcbt.hw.real.wsg50 import WSG50, WsgCommand, WsgConfig, WsgTimeoutError
    from tests.hw.real.fake_wsg50 import FakeWsg50Server, Fault

    server = FakeWsg50Server(Fault(WsgCommand.GRASP, "garbage_forever"))
    try:
        gripper = WSG50(WsgConfig(host="127.0.0.1", port=server.port, reply_timeout_s=1.0, motion_timeout_s=2.0))
        bounded(1.0 + 1.0, lambda: gripper.grasp(0.02), outcome, WsgTimeoutError)
        gripper.close()
    finally:
        server.close()


def sunrise_fails_first(behaviour: str) -> Callable[[Outcome], None]:
    def case(outcome: Outcome) -> None:
        import socket

        from fcbt.hw.real.kuka_sunrise import IiwaError, KukaSunriseIIWA
        from tests.hw.real import test_kuka_sunrise as ks
        from tests.hw.real.fake_sunrise import FakeFrameSource

        port = ks.free_port()
        app = ks.fake_app_that(behaviour, port)
        bounded(0.5 + 1.5 + 1.0, lambda: KukaSunriseIIWA(ks.config_on(port), FakeFrameSource()), outcome, IiwaError)
        app.join(timeout=5)
        try:
            with socket.create_server(("127.0.0.1", port)):
                pass
        except OSError as error:
            outcome.flag("other", f"the port is still held after the failure: {error}")

    return case


def sunrise_below_the_box(outcome: Outcome) -> None:
    from fcbt.hw.safety import SafetyLimits
    from tests.hw.real import test_kuka_sunrise as ks

    box = SafetyLimits(max_step_translation_m=0.02, workspace_min_base_m=(0, -1, 0.8), workspace_max_base_m=(1, 1, 1.5))
    robot, app = ks.connect(limits=box)
    try:
        with robot:
            for command in ([0.01, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0.01, 0], [0, 0, -0.5, 0]):
                before = robot.T_base_tcp()
                robot.move_tcp(command)
                problem = moved_too_far(before, robot.T_base_tcp(), box)
                if problem:
                    outcome.flag("over_step", f"{command}: {problem}")
        for move in (c for c in app.commands if c.startswith("MoveXYZABC")):
            if np.linalg.norm([float(v) for v in move.split()[1:4]]) > 20.0 + 1e-3:
                outcome.flag("over_step", f"sent {move}")
    finally:
        app.close()


def driver_cases() -> list[tuple[str, str, Callable[[Outcome], None]]]:
    cases = [
        ("drivers", "WSG-50 answers PENDING forever to MOVE", wsg_pending_forever),
        ("drivers", "WSG-50 trickles garbage to GRASP", wsg_garbage_forever),
        ("drivers", "Sunrise streamed 0.5 m below the box", sunrise_below_the_box),
    ]
    for behaviour in ("closes", "malformed", "endless_record", "silent"):
        cases.append(("drivers", f"Sunrise app {behaviour} before its first pose", sunrise_fails_first(behaviour)))
    return cases


def run_in_process(cls: str, name: str, case: Callable[[Outcome], None]) -> Outcome:
    """One in-process case; an exception it raises is a traceback the corpus counts."""
    outcome = Outcome(cls, name, f"in process: {name}")
    start = time.monotonic()
    try:
        case(outcome)
    except Exception as error:
        outcome.flag("traceback", f"{type(error).__name__}: {error}")
    outcome.seconds = time.monotonic() - start
    return outcome
