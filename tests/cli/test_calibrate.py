"""``uvms calibrate``: its arguments, and a bad file reported in one line."""

from __future__ import annotations

from uvms_dyn.cli import build_parser, main


def test_calibrate_takes_the_projects_flags():
    args = build_parser().parse_args(
        ["calibrate", "calibration/pool.toml", "--out", "x", "--jobs", "2", "--resume",
         "--arm", "uvms_arm", "--no-ship"]
    )  # fmt: skip
    assert (args.file, args.out, args.jobs, args.resume, args.arm, args.no_ship) == (
        "calibration/pool.toml", "x", 2, True, "uvms_arm", True
    )


def test_a_bad_calibration_file_is_one_line_and_status_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'name = "x"\n[joint_parameters]\ndeadband = { bounds = [0, 5] }\n'
        "[optimizer]\nrestarts = 0\n"
    )
    assert main(["calibrate", str(bad), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("uvms calibrate: error: ") and "optimizer.restarts = 0" in error
    assert "\n" not in error
    assert not (tmp_path / "out").exists()  # nothing written before the file is valid
