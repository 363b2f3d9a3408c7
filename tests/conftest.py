"""Shared fixtures: the ``--update-goldens`` switch and one generation of every example per session.

Generating all of ``examples/*.yaml`` takes ~30 s (the ellipsoid alone ~25 s), so it is done
once per session by :func:`generated_examples` and reused.  The ~30 s CLI run
``nhgen generate examples/*.yaml --check`` is started in the background by
:func:`committed_check` so that, on a machine with two cores, it overlaps with the
in-process generation instead of adding to it.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]  # the checkout: cli.py, gen/, examples/, generated/
EXAMPLES = ROOT / "examples"
GOLDEN_ROOT = ROOT / "generated"
BACKENDS = ("numpy", "casadi")

if str(ROOT) not in sys.path:  # plain `pytest` (not `python -m pytest`) from anywhere
    sys.path.insert(0, str(ROOT))


def example_specs() -> list[Path]:
    return sorted(EXAMPLES.glob("*.yaml"))


def subprocess_env(**extra) -> dict:
    """The environment for a child ``python``: the checkout importable, nothing else changed."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    env.update(extra)
    return env


def marked_env(**extra):
    """``(mark, env)``: a child environment with a unique marker, inherited by every process
    the child starts, so a test can find them all (:func:`processes_with`)."""
    import uuid

    mark = uuid.uuid4().hex
    return mark, subprocess_env(NHGEN_TEST_MARK=mark, **extra)


def processes_with(mark, wait=20.0):
    """Processes (other than zombies) whose environment holds ``mark``, after up to ``wait`` s."""
    import time

    import psutil

    deadline = time.monotonic() + wait
    while True:
        found = []
        for p in psutil.process_iter():
            try:
                if p.status() != psutil.STATUS_ZOMBIE and p.environ().get("NHGEN_TEST_MARK") == mark:
                    found.append(p)
            except (psutil.Error, OSError):
                continue
        if not found or time.monotonic() > deadline:
            return found
        time.sleep(0.3)


def worker_killer(control):
    """``(on_result, killed)`` for a sweep's progress callback: after the first result it
    SIGKILLs one worker of the ``distributed.Client`` ``control`` (a busy one when there is
    one) and records ``(worker address, results done)`` in ``killed``; later calls do nothing."""
    killed = []

    def on_result(done, *_):
        if killed:
            return
        busy = [w for w, keys in control.processing().items() if keys]
        pids = control.run(os.getpid)
        victim = busy[0] if busy else next(iter(pids))
        os.kill(pids[victim], signal.SIGKILL)
        killed.append((victim, done))

    return on_result, killed


@contextlib.contextmanager
def checked_local_cluster(n_workers=2):
    """The sweep layer's LocalCluster (n_workers processes, one thread each, as the commands
    start it); on exit, asserts that no worker process outlives it (multiprocessing's resource
    tracker, one per process that ever spawned, is not a worker)."""
    import time

    import psutil

    from gen.sweep import local_cluster

    def resource_tracker(p) -> bool:
        try:
            return "resource_tracker" in " ".join(p.cmdline())
        except psutil.Error:
            return False

    before = {p.pid for p in psutil.Process().children(recursive=True)}
    with local_cluster(n_workers) as c:
        yield c
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        left = [p for p in psutil.Process().children(recursive=True) if p.pid not in before and p.is_running()
                and p.status() != psutil.STATUS_ZOMBIE and not resource_tracker(p)]
        if not left:
            break
        time.sleep(0.2)
    assert not left, f"worker processes left running: {left}"


def run_cli(*args, cwd=None, env=None, timeout=300) -> subprocess.CompletedProcess:
    """``python <checkout>/cli.py ARGS`` in a subprocess; text output captured."""
    return subprocess.run([sys.executable, str(ROOT / "cli.py"), *map(str, args)], cwd=cwd or ROOT,
                          env=env or subprocess_env(), capture_output=True, text=True, timeout=timeout)


@contextlib.contextmanager
def sigint_for_children():
    """Processes started inside get SIGINT at its default disposition, as a shell gives a
    foreground job, even when this test process inherited it ignored.

    POSIX shells start background commands (``pytest ... &``, nohup, some CI runners) with
    SIGINT ignored; an ignored signal stays ignored across fork and exec (a handled one is
    reset to the default), and Python then installs no KeyboardInterrupt handler. A Ctrl-C
    test's child would never be interrupted: it runs to its end (a 20 000-sample sweep: many
    minutes) and the test fails on its timeout or on exit code 0. Here Python's own handler
    is installed around the child's start, so the child begins at the default disposition."""
    ignored = signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    if ignored:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        if ignored:
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def pytest_addoption(parser):
    parser.addoption("--update-goldens", action="store_true", default=False,
                     help="rewrite the committed generated/ tree from examples/*.yaml instead of "
                          "comparing against it")


@pytest.fixture(scope="session")
def update_goldens(request) -> bool:
    """True when pytest was run with ``--update-goldens``."""
    return bool(request.config.getoption("--update-goldens"))


@dataclass
class BackgroundRun:
    """A CLI subprocess started early and collected later (output kept in files, not pipes)."""

    args: tuple
    log_dir: Path
    process: subprocess.Popen | None = None

    def start(self):
        if self.process is None:
            self._out = open(self.log_dir / "stdout.txt", "w+", encoding="utf-8")
            self._err = open(self.log_dir / "stderr.txt", "w+", encoding="utf-8")
            self.process = subprocess.Popen([sys.executable, str(ROOT / "cli.py"), *self.args], cwd=ROOT,
                                            env=subprocess_env(), stdout=self._out, stderr=self._err,
                                            text=True)
        return self

    def result(self, timeout=300) -> subprocess.CompletedProcess:
        self.start()
        code = self.process.wait(timeout=timeout)
        self._out.seek(0)
        self._err.seek(0)
        return subprocess.CompletedProcess(self.args, code, self._out.read(), self._err.read())

    def stop(self):
        if self.process is not None:
            if self.process.poll() is None:
                self.process.kill()
                self.process.wait()
            self._out.close()
            self._err.close()


@pytest.fixture(scope="session")
def committed_check(tmp_path_factory, update_goldens):
    """``cli.py generate examples/*.yaml --check`` against the committed tree, as a BackgroundRun.

    Started at once unless ``--update-goldens`` is given (then the goldens are rewritten
    first and the check starts when a test asks for its result).
    """
    specs = [str(p.relative_to(ROOT)) for p in example_specs()]
    run = BackgroundRun(("generate", *specs, "--check"), tmp_path_factory.mktemp("committed_check"))
    if not update_goldens:
        run.start()
    yield run
    run.stop()


@pytest.fixture(scope="session")
def c_build_cache(tmp_path_factory) -> Path:
    """A ``$XDG_CACHE_HOME`` for the compiled C kernels, shared by the whole run: a library
    (named by the hash of its source, flags, compiler and CPU) is built once, not once per
    test module, and never in the user's cache. Under pytest-xdist the workers share it
    (their temporary folders are siblings); two workers building the same library at once is
    safe, each compiles into a temporary file and renames it into place."""
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent  # the run's folder above the workers' popen-gwN folders
    folder = base / "c-build-cache"
    folder.mkdir(exist_ok=True)
    return folder


@dataclass(frozen=True)
class Generated:
    root: Path  # tmp folder holding <name>/{numpy_kernels.py, casadi_kernels.py, manifest.json}
    modules: dict  # name -> gen.pipeline.GeneratedModule


@pytest.fixture(scope="session")
def _generated(tmp_path_factory) -> Generated:
    from gen.emit import write_tree_atomic
    from gen.pipeline import generate

    root = tmp_path_factory.mktemp("generated")
    modules = {}
    for spec in example_specs():
        result = generate(spec, BACKENDS)
        assert result.name not in modules, f"two examples share the name {result.name!r}"
        write_tree_atomic(root / result.name, result.files)
        modules[result.name] = result
    assert modules, f"no examples found in {EXAMPLES}"
    return Generated(root, modules)


@pytest.fixture(scope="session")
def generated_examples(_generated) -> dict:
    """{name: GeneratedModule} for every examples/*.yaml, generated once per session (both backends)."""
    return _generated.modules


@pytest.fixture(scope="session")
def generated_tree(_generated) -> Path:
    """The tmp folder into which :func:`generated_examples` were written with write_tree_atomic."""
    return _generated.root


# -- the fast tier: `python -m pytest -m "not slow"` ------------------------------------------

# Fixtures that generate examples (tens of seconds once per session or module).
SLOW_FIXTURES = {"generated_examples", "generated_tree", "_generated", "committed_check"}
# A test whose body starts the CLI or another Python (a child python imports sympy and
# usually derives a spec: seconds each on two shared cores).
# Modules whose fixtures derive models (tens of seconds), and in-process tests measured over
# ~3 s with --durations=0 (by name, parameters aside).
SLOW_MODULES = {"test_backends_agree.py", "test_dynamics.py", "test_regrasp.py", "test_packaging.py"}
SLOW_TESTS = {
    "test_lie_systems.py::test_antisymmetry_and_jacobi_on_generated_kernels",
    "test_lie_systems.py::test_spheres_of_different_radii_reach_rank_five_at_degree_three",
    "test_lie_systems.py::test_equal_spheres_are_holonomic_at_every_depth",
    "test_lie_systems.py::test_named_basis_and_bad_basis",
    "test_limits.py::test_parameters_at_the_limit_are_accepted",
    "test_limits.py::test_big_spec_file_is_refused_before_reading",
    "test_rolling_independent.py::test_twist_and_sliding_directions_and_two_fingers",
    "test_forms.py::test_forms_match_finite_differences_of_the_definitions",
    "test_forms.py::test_cylinder_closed_forms_numeric",
    "test_triangular.py::test_steps_1_to_3_in_22_intervals_reach_goals_the_compact_plan_cannot",
    "test_planners_ls.py::test_sphere_steering_within_1e6",
    "test_fuzz.py::test_expressions_parse_or_get_a_located_error",
}
SLOW_CALLS = ("run_cli(", "subprocess.run(", "subprocess.Popen(", "BackgroundRun(", "cli.main(")


def _starts_a_process(function) -> bool:
    import inspect

    try:
        source = inspect.getsource(function)
    except (OSError, TypeError):
        return False
    return any(call in source for call in SLOW_CALLS)


def pytest_collection_modifyitems(config, items):
    """Mark ``slow`` (besides explicit ``@pytest.mark.slow``) every test that uses a generating
    fixture or starts a process; ``-m "not slow"`` then runs the in-process unit tests only."""
    for item in items:
        function = getattr(item, "function", None)
        if item.get_closest_marker("slow") is not None or function is None:
            continue
        where = f"{item.path.name}::{item.originalname}"
        if (item.path.name in SLOW_MODULES or where in SLOW_TESTS
                or SLOW_FIXTURES.intersection(getattr(item, "fixturenames", ())) or _starts_a_process(function)):
            item.add_marker(pytest.mark.slow)
