"""``armlab simulate --plot`` writes each figure once, as PNG; ``--svg`` adds an SVG copy of each."""

from __future__ import annotations

from typer.testing import CliRunner

from armlab.cli.app import app

_FIGURES = ("responses", "trajectory", "tool_path")


def test_simulate_plot_writes_png_and_svg_only_when_asked(tmp_path):
    runner = CliRunner()
    for flags, suffixes in (([], {".png"}), (["--svg"], {".png", ".svg"})):
        out = tmp_path / ("svg" if flags else "png")
        argv = ["simulate", "prrr", "--duration", "0.2", "--plot", *flags, "--out", str(out)]
        r = runner.invoke(app, argv)
        assert r.exit_code == 0, r.output
        files = sorted(p.name for p in out.iterdir())
        expected = sorted(f"prrr_pd_step_{f}{s}" for f in _FIGURES for s in suffixes)
        assert files == expected
        for name in files:
            assert (out / name).stat().st_size > 1000
            assert f"wrote {out / name}" in " ".join(r.stdout.split())


def test_simulate_plot_does_not_import_matplotlib(tmp_path):
    """The PNG figures are drawn by the raster figures: a command writing them never imports
    matplotlib (which alone takes longer than drawing the three)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from armlab.cli import main\n"
        f"sys.argv = ['armlab', 'simulate', 'prrr', '--duration', '0.3', '--plot', '--out', {str(tmp_path)!r}]\n"
        "try:\n"
        "    main()\n"
        "except SystemExit as e:\n"
        "    assert not e.code, e.code\n"
        "print('MPL', sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "MPL []" in r.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"prrr_pd_step_{f}.png" for f in _FIGURES
    )


def test_a_figure_that_cannot_be_written_is_one_error_line(tmp_path):
    (tmp_path / "prrr_pd_step_responses.png").mkdir()  # a folder where the file should go
    r = CliRunner().invoke(
        app, ["simulate", "prrr", "--duration", "0.2", "--plot", "--out", str(tmp_path)]
    )
    assert r.exit_code == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: figure responses: "), r.stderr
    assert "prrr_pd_step_responses.png" in lines[0]
