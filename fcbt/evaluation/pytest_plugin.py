"""pytest plugin (entry point ``fcbt``): collect ``*.fcbt.yaml`` tree specs as tests beside normal tests.

Each spec is one test item; a failing one reports which episode, which leaf and what went wrong.
"""

from __future__ import annotations

import pytest

from fcbt.errors import FcbtError
from fcbt.evaluation.regression import SpecError, check_spec, load_spec

SPEC_SUFFIX = ".fcbt.yaml"


class SpecFailedError(FcbtError):
    """A spec's expectations were not met (the message lists each failure)."""


def pytest_collect_file(parent, file_path):
    if file_path.name.endswith(SPEC_SUFFIX):
        return SpecFile.from_parent(parent, path=file_path)
    return None


def pytest_configure(config) -> None:
    config.addinivalue_line("markers", "fcbt_spec: a tree-level regression spec (*.fcbt.yaml)")


class SpecFile(pytest.File):
    """A ``*.fcbt.yaml`` file: one spec, one test."""

    def collect(self):
        name = self.path.name[: -len(SPEC_SUFFIX)]
        item = SpecItem.from_parent(self, name=name)
        item.add_marker(pytest.mark.fcbt_spec)
        item.add_marker(pytest.mark.render)
        yield item


class SpecItem(pytest.Item):
    """Checks one spec by running its tree on its seeds."""

    def runtest(self) -> None:
        try:
            result = check_spec(load_spec(self.path))
        except SpecError as error:  # a malformed spec or run log
            raise SpecFailedError(str(error)) from None
        if not result.passed:
            raise SpecFailedError(result.report())

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, SpecFailedError):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, 0, f"fcbt spec: {self.name}"
