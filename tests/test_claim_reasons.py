"""Every claim's reason runs on a study where every claim fails; claims of two studies side by side."""

import pandas as pd
import pytest
from claim_study import cycling_study, rowing_summary

from fessim.thesis.claim import Claim
from fessim.thesis.claims import CLAIMS, ROWING_CLAIMS, check_claims, claims_side_by_side_markdown

FALLBACKS = ("the reason needs the missing", "the reason cannot be computed")


def summary(rows):
    base = {"subject": "1.80 m", "seed": 0, "status": "completed", "reason": None, "run": "x"}
    return pd.DataFrame([{**base, **row} for row in rows])


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Every claim checked on the synthetic studies of claim_study, where each fails."""
    folder = tmp_path_factory.mktemp("study")
    return check_claims(cycling_study(folder), CLAIMS, folder) + check_claims(rowing_summary(), ROWING_CLAIMS, folder)


@pytest.mark.parametrize("index", range(len(CLAIMS) + len(ROWING_CLAIMS)))
def test_every_failed_claim_gets_its_own_measured_reason(results, index):
    result = results[index]
    assert result.holds is False, result.measured
    text = result.explanation
    assert text and "\n" not in text and not text.startswith(FALLBACKS), text
    assert len({r.explanation for r in results}) == len(results)  # no reason is another's


def test_reasons_say_the_hand_computed_numbers(results):
    reason = {r.claim.check.__name__: r.explanation for r in results}
    # the torque runs are named; 2 N m/(rad/s) x 250 deg/s = 8.73 N m
    assert "qh-manual torque 30, qh-pi1 torque 30 deg/s" in reason["overshoot_above_50"]
    assert "8.7 N m at 250 deg/s" in reason["overshoot_above_50"]
    # stim_mean_RQ 0.1 of stim_nonzero_mean_RQ 0.4: stimulated in 25 % of the steps
    assert "in 25% of the control steps against 25%" in reason["pi1_beats_manual_without_modifications"]
    # the oscillator trace peaks at 4 rad/s = 229 deg/s before 20 s
    assert "peaks at 229 deg/s" in reason["osc_overshoot_below_30"]
    # bushing 3's load in t1 (14-19 s) is -12 and -14 N m: mean 13.0, sample standard deviation 1.4
    assert "13.0 +- 1.4 N m" in reason["bushing_3_errors"]
    # u = 0.2 / 2 = 0.1 per group; 0.1 x 30 / (0.1 x 30 + 30) = 0.091; with T_f 3 s the ratio is 8 / 10
    fatigue = reason["fatigue_halves_manual_error"]
    assert "stimulation is 0.100" in fatigue and "is 0.091" in fatigue and "the ratio is 0.80" in fatigue
    # ATT+AMP 0.6 against ATT 0.45 m/s is +33 %; ATT+OSC's stroke starts 60 / 12 = 5.0 s apart
    assert "(+33 %)" in reason["amp_velocity_like_att"]
    strokes = reason["osc_more_strokes_than_constant_half"]
    assert "att-osc 5.0 s" in strokes and "rows 4 strokes, 24 strokes/min" in strokes


def test_a_reason_that_cannot_find_its_run_says_which():
    claim = next(c for c in CLAIMS if c.check.__name__ == "fatigue_halves_manual_error")
    table = summary([{"controller": "qh-manual", "environment": e, "t1_max_error_deg_s": 10.0}
                     for e in ("none", "fatigue T_r 30 s")])
    result = claim.evaluate(table)
    assert result.holds is False
    assert result.explanation == "the reason needs the missing trace of qh-manual / fatigue T_r 30 s (no study folder)"


def test_a_reason_that_crashes_is_not_hidden():
    def check(table):
        return "measured", False

    def reason(table, study_dir):
        raise TypeError("a bug")

    with pytest.raises(TypeError, match="a bug"):
        Claim("0", "a claim", check, reason).evaluate(summary([]))


def overshoots(torque_deg_s):
    return summary([{"controller": c, "environment": e, "overshoot_deg_s": torque_deg_s if e == "torque" else 60.0}
                    for c in ("qh-manual", "qh-pi1") for e in ("none", "noise", "torque")])


def test_a_claim_that_holds_has_no_explanation():
    held = check_claims(overshoots(55.0))[0]
    assert held.holds is True and held.explanation == ""


def test_claims_side_by_side_count_what_holds_in_each_column():
    fails, holds = check_claims(overshoots(30.0))[:1], check_claims(overshoots(55.0))[:1]
    text = claims_side_by_side_markdown({"equipment fessim": fails, "equipment lab-2016": holds})
    header, _, row, total = text.splitlines()
    assert header.count("holds") == 2 and "equipment lab-2016" in header
    assert "| no |" in row and "| yes |" in row
    assert total.count("**0 of 1**") == 1 and total.count("**1 of 1**") == 1


def test_reproduce_writes_each_claim_with_its_reason(tmp_path, monkeypatch):
    """`fessim reproduce` on the synthetic studies (the study itself not run): claims.md and report.html."""
    from typer.testing import CliRunner

    import fessim.cli.main as cli

    monkeypatch.setattr(cli, "_run_study_with_progress", lambda runs, where, scheduler, workers: cycling_study(where))
    result = CliRunner().invoke(cli.app, ["reproduce", "cycling", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "0 of 24 claims hold here" in result.output
    rows = (tmp_path / "claims.md").read_text().splitlines()[4:-1]
    assert len(rows) == 24 and all(" | no | " in row for row in rows)
    assert "8.7 N m at 250 deg/s" in rows[0]
    page = (tmp_path / "report.html").read_text()
    assert "measured here: 0 of 24 hold" in page and page.count("<td class='no'>no</td>") == 24
