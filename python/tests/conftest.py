"""Shared pytest setup: a `report` fixture whose lines are printed in the terminal summary."""

from __future__ import annotations

from collections.abc import Callable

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
