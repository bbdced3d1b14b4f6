"""The time loop every run steps through (sph.simulation.TimeLoop.run), on a solver of exact
steps (Δt = 1/16 s, a binary fraction, so that step times carry no rounding): a row an interval
after the last, snapshots at the multiples of their interval or an interval after the last, both
at the end; each launch stops at the first step that reaches an output, and a watch that ends
the run ends it at that step."""
import math

import pytest

from sph.simulation import Cadence, RunWatch, Schedule, TimeLoop

DT = 1.0 / 16


class ExactSolver:
    """Steps of DT, up to ``per_launch`` a launch, a launch ending at the first step with
    t ≥ t_stop (the contract of sph.solver.Solver.advance)."""

    def __init__(self, per_launch: int):
        self.per_launch = per_launch
        self.t, self.steps, self.dt, self.last_dt = 0.0, 0, DT, 0.0
        self.launch_ends = []

    def initialise(self):
        self.f = self

    def to_numpy(self, *names):
        return {"t": self.t}

    def advance(self, t_stop):
        for _ in range(self.per_launch):
            self.steps += 1
            self.t = self.steps * DT
            self.last_dt = DT
            if self.t >= t_stop:
                break
        self.launch_ends.append(self.t)


class Writer:
    def __init__(self):
        self.rows, self.snapshots = [], []

    def add_row(self, row):
        self.rows.append(row["time_s"])

    def add_snapshot(self, time, step, arrays):
        assert step == round(time / DT) and arrays["t"] == time
        self.snapshots.append(time)


class Nothing:
    def compute(self):
        return {}

    def diagnostics(self, solver):
        return {}


class StopAt(RunWatch):
    """Ends the run at the first step from ``t_end`` on; counts the launches it saw."""

    def __init__(self, t_end):
        self.t_end, self.seen, self.finished = t_end, [], 0

    def observe(self, solver, writer):
        self.seen.append(solver.t)
        return solver.t >= self.t_end

    def next_stop(self):
        return self.t_end

    def finish(self, solver, writer):
        self.finished += 1


def _run(schedule, per_launch=3, watch=None):
    loop = TimeLoop()
    loop.solver, loop.scene, loop.diagnostics, loop.schedule = ExactSolver(per_launch), Nothing(), Nothing(), schedule
    if watch is not None:
        loop.watch = watch
    writer = Writer()
    loop.run(writer, progress=lambda t, dt, steps: None)
    return loop.solver, writer


def _first_step_from(times):
    return [math.ceil(t / DT - 1e-9) * DT for t in times]


def test_rows_and_aligned_snapshots_fall_on_the_first_step_that_reaches_them():
    slack = 1e-12
    solver, w = _run(Schedule(1.0, Cadence(0.25, slack=slack), Cadence(0.3, aligned=True, slack=slack)))
    assert w.rows == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert w.snapshots == [0.0] + _first_step_from([0.3, 0.6, 0.9]) + [1.0]
    assert solver.t == 1.0 and solver.steps == 16
    # a launch of up to three steps stops at each output: no output waits for a launch's end
    assert set(w.rows + w.snapshots) - {0.0} <= set(solver.launch_ends)


def test_snapshots_an_interval_after_the_last():
    solver, w = _run(Schedule(1.0, Cadence(0.5), Cadence(0.3)))
    first = _first_step_from([0.3])[0]  # 0.3125
    second = _first_step_from([first + 0.3])[0]  # 0.625
    third = _first_step_from([second + 0.3])[0]  # 0.9375
    assert w.snapshots == [0.0, first, second, third, 1.0]
    assert w.rows == [0.0, 0.5, 1.0]


def test_a_row_every_step_with_interval_zero():
    solver, w = _run(Schedule(0.5, Cadence(0.0), Cadence(1.0, aligned=True)), per_launch=1)
    assert w.rows == [k * DT for k in range(9)]
    assert w.snapshots == [0.0, 0.5]


def test_the_watch_ends_the_run_at_its_step_with_a_last_row_and_snapshot():
    watch = StopAt(0.4)
    solver, w = _run(Schedule(1.0, Cadence(1.0), Cadence(1.0)), watch=watch)
    end = _first_step_from([0.4])[0]
    assert solver.t == end == w.rows[-1] == w.snapshots[-1]
    assert watch.seen[0] == 0.0 and watch.seen[-1] == end  # after initialise and after each launch
    assert watch.finished == 1


def test_the_end_is_reached_within_its_rounding():
    """A run ends at the first step within 1e-12 of its end below it, not one step later."""
    solver, w = _run(Schedule(1.0 + 1e-13, Cadence(1.0), Cadence(1.0)))
    assert solver.t == 1.0 and w.rows[-1] == 1.0


@pytest.mark.parametrize("aligned", [True, False])
def test_cadence_after(aligned):
    c = Cadence(0.3, aligned=aligned)
    assert c.after(0.3125) == pytest.approx(0.6 if aligned else 0.6125, abs=1e-15)
