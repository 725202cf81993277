"""Helpers of the fault-injection suite: good input files, corrupted copies, and a checked command run."""

import os
import subprocess
import sys
from pathlib import Path

import can

from ecuboost.cli import main
from ecuboost.hil.signals import bus_map

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "src" / "ecuboost" / "data" / "scenarios"


def step_csv(path, n=400, Ts=0.01):
    """Write a duty step 30 -> 50 % at t = 1 s with a first-order p_ic response (kPa); return the path."""
    lines = ["t,wg_dc,p_ic,N"]
    for k in range(n):
        t = k * Ts
        u = 30.0 if t < 1.0 else 50.0
        y = 150.0 - (0.0 if t < 1.0 else 20.0 * (1.0 - 2.718281828 ** (-(t - 1.0) / 0.3)))
        lines.append(f"{t:.3f},{u},{y:.4f},3000")
    path.write_text("\n".join(lines) + "\n")
    return path


def bus_log(path, n=400):
    """Write a valid bus log (EngineSensors and ActuatorState every 10 ms, E2E-protected) at ``path``; return it."""
    codec = bus_map().codec
    sensors, actuator = codec["EngineSensors"], codec["ActuatorState"]
    with can.Logger(str(path)) as log:
        for k in range(n):
            t = 1000.0 + 0.01 * k
            payload = sensors.encode_protected({"CmdEcho": 0, "p_ic": 150.0 + (k % 7), "N": 3000.0,
                                                "throttle": 100.0, "p_amb": 100.0}, k)
            log(codec.frame("EngineSensors", payload, t))
            log(codec.frame("ActuatorState", actuator.encode({"p_wg": 120.0, "wg_pos": 40.0, "p_ac": 150.0,
                                                               "p_bc": 100.0}), t + 1e-4))
    return path


def files_under(directory) -> set:
    """Return every file path below ``directory`` (hidden temporary files included)."""
    return {p for p in Path(directory).rglob("*") if p.is_file()}


def run_main(capsys, argv) -> tuple:
    """Run ``ecuboost argv`` in this process; return (exit code, stdout, stderr)."""
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def run_process(argv, limit_file_bytes=None, timeout=300) -> subprocess.CompletedProcess:
    """Run ``python -m ecuboost argv`` as a process (optionally with RLIMIT_FSIZE, a full disk); return the result."""
    def limit():
        import resource

        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_file_bytes, limit_file_bytes))

    return subprocess.run([sys.executable, "-m", "ecuboost", *map(str, argv)], capture_output=True, text=True,
                          timeout=timeout, preexec_fn=limit if limit_file_bytes else None,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})


def one_line_error(command, err) -> str:
    """Return the single error line of ``err``; fail on more lines (besides a peer's 'running on'), a traceback or numpy reprs."""
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(f"ecuboost {command}: running on")]
    assert len(lines) == 1, err
    assert lines[0].startswith(f"ecuboost {command}: error: "), err
    assert "Traceback" not in err and "np.float" not in err and "np.int" not in err, err
    return lines[0]
