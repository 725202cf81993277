"""Test-session set-up: the test tiers, one BLAS thread per process, the numba cache warmed once per session, the
sweeps' rates judged once."""

import os
from fnmatch import fnmatch

import pytest
import sweeps

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# The tier of each test module (first matching pattern wins; docs/architecture.md, "Tests"). A test
# marked `statistical` (or `slow`) or `vcan` in its module keeps that mark whatever its module's tier.
MODULE_TIERS = (
    ("test_units.py", "unit"), ("test_tomlfile.py", "unit"), ("test_jsonfile.py", "unit"),
    ("test_measured.py", "unit"), ("test_plant_*.py", "unit"), ("test_controller_*.py", "unit"),
    ("test_calibration.py", "unit"), ("test_identify_model.py", "unit"), ("test_tuning_imc.py", "unit"),
    ("test_tuning_metrics.py", "unit"), ("test_bus_codec.py", "unit"), ("test_numeric_*.py", "unit"),
    ("test_architecture.py", "unit"), ("test_sweeps.py", "unit"),
    ("test_analysis_hidden.py", "statistical"), ("test_faults_sweep.py", "statistical"),
    ("test_faults_signals.py", "e2e"), ("test_benchmarks.py", "e2e"), ("test_tools_rates.py", "e2e"),
    ("test_bus_realtime.py", "e2e"), ("test_tuning_workers.py", "e2e"), ("test_cli.py", "e2e"),
    ("test_hil_peerprocess.py", "e2e"),
)
# End-to-end tests that also run in the default command: one of each kind of process-level run.
SMOKE = (
    "test_cli.py::*",
    "test_benchmarks.py::test_every_benchmark_is_covered",
    "test_benchmarks.py::test_quick_mode_runs_and_prints_json[[]tick.py[]]",
    "test_faults_signals.py::test_analyze_on_sigint_writes_nothing",
    "test_faults_signals.py::test_bench_or_demo_on_a_signal_logs_every_sent_frame_and_writes_partial_metrics[[]demo-SIGINT[]]",
    "test_bus_realtime.py::test_deadlines_are_on_the_grid_and_do_not_drift",
    "test_bus_realtime.py::test_an_overrun_counts_misses_and_stays_on_the_grid",
    "test_hil_peerprocess.py::test_a_signal_ends_the_plant_with_130_or_143_and_partial_stats[[]SIGTERM[]]",
    "test_tuning_workers.py::test_results_come_back_in_case_order_over_several_maps",
)


def module_tier(filename: str) -> str:
    """The tier of a test module by its file name: the first pattern of MODULE_TIERS it matches, else component."""
    return next((tier for pattern, tier in MODULE_TIERS if fnmatch(filename, pattern)), "component")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Give every test its tier mark (and `smoke` to the end-to-end runs of the default command) before selection."""
    for item in items:
        own = {mark.name for mark in item.iter_markers()}
        if "vcan" in own:
            continue
        filename = os.path.basename(str(item.fspath))
        tier = "statistical" if own & {"statistical", "slow"} else module_tier(filename)
        item.add_marker(getattr(pytest.mark, tier))
        if sweeps.is_seed_test(item):
            sweeps.move_expected_miss(item)
        if tier == "e2e" and any(fnmatch(f"{filename}::{item.name}", pattern) for pattern in SMOKE):
            item.add_marker(pytest.mark.smoke)


def pytest_sessionstart(session):
    """Compile the plant, controller and run kernels once, before any worker starts, so workers load the cache."""
    if hasattr(session.config, "workerinput") or os.environ.get("ECUBOOST_NO_WARMUP"):
        return
    import warmup

    warmup.compile_kernels()


@pytest.fixture
def sweep(request, record_property):
    """The running seed test's handle on its sweep (tests/sweeps.py)."""
    return sweeps.Seed(request.node, record_property)


def pytest_runtest_logreport(report):
    """Add a seed test's recorded outcome to its sweep (in the controlling process: every worker's reports)."""
    if report.when == "call":
        sweeps.collect(report.user_properties)


def pytest_sessionfinish(session):
    """In a test worker: hand the hidden-effect counts over; in the controlling process: judge the sweeps' rates."""
    if hasattr(session.config, "workeroutput"):
        import rates

        session.config.workeroutput["rates"] = rates.export()
        return
    if not sweeps.judge()[0] and session.exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    """In the controlling process: add a finished worker's hidden-effect counts."""
    import rates

    rates.merge(getattr(node, "workeroutput", {}).get("rates", []))


def pytest_terminal_summary(terminalreporter):
    """The sweeps' verdicts, the fits' coverage table and the hidden-effect rates table, when those tests ran."""
    import rates

    verdicts = sweeps.judge()[1]
    if verdicts:
        terminalreporter.write_sep("-", "sweeps (rates judged once per sweep over its seeds)")
        for line in verdicts:
            terminalreporter.write_line(line)
    fits = [row for totals in sweeps.SWEEPS.values() for row in totals["rows"]]
    if fits:
        import fit_rates

        terminalreporter.write_sep("-", "hidden-engine fits: coverage per parameter, generator and length")
        for line in fit_rates.table(fits):
            terminalreporter.write_line(line)
    lines = rates.table()
    if lines:
        terminalreporter.write_sep("-", "hidden-effect rates (detected: supported, parameters in tolerance, "
                                        "held-out gain > 0)")
        for line in lines:
            terminalreporter.write_line(line)
