"""`uvms reproduce --quick` end to end through the CLI entry point."""

from __future__ import annotations

import numpy as np

from uvms_dyn.cli import main
from uvms_dyn.experiment.record import load_run
from uvms_dyn.paper import paper_data
from uvms_dyn.reproduce.experiments import METHODS, PAGE_METHODS


def test_reproduce_quick_end_to_end(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    report = (out / "report.md").read_text()
    assert "QUICK MODE" in report
    for title in ("Table 2", "Table 3", "Table 4", "Table 5"):
        assert title in report and title in printed
    # The paper's numbers stand beside ours, with its reduced-by percentages.
    tables = paper_data()["tables"]
    assert "(0.360, 0.620, 0.430, 0.550)" in report  # Table 2 overshoot, proposed
    assert "(47.06, 39.22, 56.12, 60.14) %" in report  # Table 2 overshoot, reduced by
    assert f"{tables['table5']['sddcv']['comparison'][0]:.3f}" in report
    assert "ours, reduced by" in report
    for preset in ("paper", "sim"):
        for stem in ("fig3a_step1", "fig3b_step2", "fig4_sine", "fig5_voltage", "uncertainty_sine"):
            assert (out / f"{stem}_{preset}.png").read_bytes()[:4] == b"\x89PNG"
    for scenario in ("paper_step1", "paper_step2", "paper_sine"):
        for method in METHODS:
            record = load_run(out / scenario / method.label)
            assert np.all(np.isfinite(record.eta))
            assert record.provenance["preset"] == (method.preset or "default")
            has_page = (out / scenario / method.label / "playback.html").is_file()
            assert has_page == (method in PAGE_METHODS)
    assert main(["reproduce", "--quick", "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert main(["reproduce", "--quick", "--out", str(tmp_path / "other"), "--jobs", "0"]) == 2
    assert "jobs: expected an integer >= 1" in capsys.readouterr().err
