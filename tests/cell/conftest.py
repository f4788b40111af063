"""Shared fixtures: the default cell, empty and with the starter-motor stand-in."""

import pytest

from agents.cell import Cell, stand_in_motor


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell.default()


@pytest.fixture(scope="module")
def motor_cell() -> Cell:
    c = Cell.default()
    c.set_object(mesh=stand_in_motor())
    return c
