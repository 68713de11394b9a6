"""A thesis claim as one record: where it comes from, what it says, its check and its reason.

A check reads a study summary and returns (what was measured, whether the claim holds); a reason
reads the same summary (and, where it needs a signal, the runs' traces in the study folder) and
says with numbers why the claim fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pandas as pd


class Missing(Exception):
    """A run the claim needs is absent, failed or lacks the metric."""


@dataclass(frozen=True)
class Claim:
    """A claim of the thesis, with the figures it comes from, its check and its reason."""

    figures: str
    text: str
    check: Callable[[pd.DataFrame], tuple[str, bool]]
    reason: Callable[[pd.DataFrame, Path | None], str]

    def evaluate(self, table: pd.DataFrame, study_dir: Path | None = None) -> ClaimResult:
        """The claim checked on a study summary; when it fails, with its measured reason."""
        explanation = ""
        try:
            measured, holds = self.check(table)
            if not holds:
                explanation = self.explain(table, study_dir)
        except Missing as missing:
            measured, holds = f"not evaluated: {missing}", None
        except (ValueError, ZeroDivisionError) as error:
            measured, holds = f"cannot evaluate: {error}", None
        return ClaimResult(self, measured, bool(holds) if holds is not None else None, explanation)

    def explain(self, table: pd.DataFrame, study_dir: Path | None = None) -> str:
        """The measured reason the claim fails; what is missing if it cannot say."""
        try:
            return self.reason(table, study_dir)
        except Missing as missing:
            return f"the reason needs the missing {missing}"
        except (ValueError, ZeroDivisionError, KeyError) as error:
            return f"the reason cannot be computed: {error}"


@dataclass(frozen=True)
class ClaimResult:
    """A thesis claim beside what this project measures."""

    claim: Claim
    measured: str
    holds: bool | None  # None: could not be evaluated (a run or a metric missing)
    explanation: str = ""  # why it fails (or the condition under which it holds), measured
