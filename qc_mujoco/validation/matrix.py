"""The whole matrix: every part run in turn, graded, as one :class:`Validation`."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from qc_mujoco import runner
from qc_mujoco.validation import grading
from qc_mujoco.validation.agreement import AgreementMap, agreement_map, map_work
from qc_mujoco.validation.config import QUICK, Config
from qc_mujoco.validation.contact_convergence import ContactConvergence, contact_convergence, contact_work
from qc_mujoco.validation.convergence import Convergence, convergence, convergence_work
from qc_mujoco.validation.frequency import FrequencyCheck, frequency_response, frequency_work
from qc_mujoco.validation.grading import Check
from qc_mujoco.validation.modes import ModeTable, mode_table, modes_work
from qc_mujoco.validation.runs import RunLog, no_progress
from qc_mujoco.validation.sanity import Sanity, sanity, sanity_work


@dataclass(frozen=True)
class Validation:
    """Everything ``qc-mujoco validate`` measured.

    Attributes:
      config: what was run.
      convergence, modes, frequency, agreement, contact, sanity: the parts' results.
      runs: engine runs made; warned_runs: label -> {warning: count} of those that warned.
      checks: the graded checks (Check), in report order.
      wall_time_s: the whole matrix [s]; timings_s: part name -> seconds.
      provenance: versions and model hash (runner.provenance).
    """

    config: Config
    convergence: Convergence
    modes: ModeTable
    frequency: FrequencyCheck
    agreement: AgreementMap
    contact: ContactConvergence
    sanity: Sanity
    runs: int
    warned_runs: dict
    checks: tuple
    wall_time_s: float
    timings_s: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Every check passed."""
        return all(c.passed for c in self.checks)

    @property
    def failed(self) -> list[str]:
        """Names of the checks that failed."""
        return [c.name for c in self.checks if not c.passed]


def work(config: Config) -> int:
    """Total progress units of run_matrix (roughly proportional to time; see runs.COST_*)."""
    return (convergence_work(config) + modes_work(config) + frequency_work(config) + map_work(config)
            + contact_work(config) + sanity_work(config))


def grade(config: Config, conv: Convergence, modes: ModeTable, freq: FrequencyCheck, contact: ContactConvergence,
          sane: Sanity, log: RunLog, *, agreement: AgreementMap | None = None) -> list[Check]:
    """The checks whose failure makes ``qc-mujoco validate`` exit 1 (the agreement map's
    where it is given)."""
    return (grading.grade_convergence(config, conv) + grading.grade_modes(config, modes)
            + [grading.grade_bode(config, freq)]
            + (grading.grade_agreement(config, agreement) if agreement is not None else [])
            + grading.grade_contact(config, contact)
            + grading.grade_sanity(config, sane) + [grading.grade_warnings(log)])


def run_matrix(config: Config = QUICK, *, progress=no_progress) -> Validation:
    """Run the parts and grade them. ``progress(what, n)`` is told of n more units done
    (see :func:`work`) after each piece."""
    start = time.perf_counter()
    log = RunLog()
    timings = {}

    def timed(name, fn, **kw):
        t0 = time.perf_counter()
        out = fn(config, progress=progress, **kw)
        timings[name] = time.perf_counter() - t0
        return out

    conv = timed("convergence", convergence, log=log)
    modes = timed("modes", mode_table)
    freq = timed("frequency_response", frequency_response, log=log)
    amap = timed("agreement_map", agreement_map, log=log)
    contact = timed("contact_convergence", contact_convergence, log=log)
    sane = timed("sanity", sanity, log=log)
    checks = grade(config, conv, modes, freq, contact, sane, log, agreement=amap)
    return Validation(config, conv, modes, freq, amap, contact, sane, log.count, dict(log.warned), tuple(checks),
                      time.perf_counter() - start, timings, runner.provenance(config.vehicles[0]))
