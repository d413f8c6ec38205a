"""Shared pytest setup: headless MuJoCo and matplotlib, and a `report` fixture whose lines are
printed in the terminal summary."""

from __future__ import annotations

import os
from collections.abc import Callable

# Before any test module imports mujoco or matplotlib: MuJoCo picks its GL backend at import,
# and the offscreen one (EGL) is the one a headless machine has.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("MPLBACKEND", "Agg")

import pytest

_REPORT: dict[str, list[str]] = {}


@pytest.fixture(scope="session")
def report() -> Callable[[str, str], None]:
    """``report(section, line)``: print ``line`` now (visible with -s) and in the summary."""

    def add(section: str, line: str) -> None:
        print(line)
        _REPORT.setdefault(section, []).append(line)

    return add


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    for section, lines in _REPORT.items():
        terminalreporter.section(section)
        for line in lines:
            terminalreporter.write_line(line)
